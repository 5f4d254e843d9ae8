// Contact per finger by strain-gauge threshold with hysteresis (paper §3.3), and the grasp
// coordination of §3.3: a finger that touches first is suspended until every selected finger
// touches, then the grasp goes on.
#pragma once

#include <array>
#include <cstdint>

#include "control/config.hpp"

namespace teleop::control {

class ContactDetector {
public:
    enum class Edge : std::uint8_t { none, touched, released };

    explicit ContactDetector(const ContactConfig& cfg) noexcept;
    void reset() noexcept;

    // Every tick: joint torque [N*m] from the strain gauge, joint angle [rad]. A non-finite input
    // is counted and leaves the state unchanged.
    Edge update(double joint_torque, double joint_angle) noexcept;

    bool in_contact() const noexcept { return in_contact_; }
    double filtered_torque() const noexcept { return filtered_; }
    // Contact angle for the estimator's x: the (filter-aligned) angle of the last tick whose
    // filtered torque was still below off_torque before the touch. Closer to the true touch than
    // the angle at the on_torque crossing (docs/estimator.md has the bias figures).
    double contact_angle() const noexcept { return contact_angle_; }
    std::uint64_t bad_input() const noexcept { return bad_input_; }
    std::uint64_t touches() const noexcept { return touches_; }

private:
    static constexpr int kMax = 64;
    ContactConfig cfg_;
    std::array<double, kMax> torque_{};
    std::array<double, kMax> angle_{};
    int head_ = 0, count_ = 0;
    double sum_ = 0.0, filtered_ = 0.0;
    double candidate_ = 0.0, contact_angle_ = 0.0;
    bool in_contact_ = false, has_candidate_ = false;
    std::uint64_t bad_input_ = 0, touches_ = 0;
};

// Which fingers may close this tick. Stateless: a selected finger in contact holds (closing
// suspended, opening still allowed) while any other selected finger has not touched.
struct Coordination {
    std::array<bool, kFingers> may_close{};
    bool all_touching = false;  // every selected finger in contact: the grasp proper
    bool any_touching = false;
};

Coordination coordinate(const std::array<bool, kFingers>& selected,
                        const std::array<bool, kFingers>& in_contact) noexcept;

}  // namespace teleop::control
