// Position mapping of §3.2: Delta theta = k_p * Delta P_mz (Eq. 11) for the selected fingers,
// Falcon x -> spread. The grip buttons toggle control of F1, F2, F3 and spread; an unselected
// finger holds, so releasing control and moving back is the clutch that lets ~10 cm of Falcon
// travel close a 140 deg finger. Closing stops at the force cap and while coordination holds the
// finger; opening is always allowed.
#pragma once

#include <array>
#include <cstdint>

#include "control/config.hpp"

namespace teleop::control {

enum Button : int { button_f1 = 0, button_f2 = 1, button_f3 = 2, button_spread = 3 };

struct GripInput {
    double x = 0.0, y = 0.0, z = 0.0;         // Falcon grip position [m]
    std::array<bool, 4> buttons{};            // held state of F1 F2 F3 spread
};

struct FingerTargets {
    std::array<double, kFingers> finger{};    // joint targets [rad], 0 open .. finger_max closed
    double spread = 0.0;                      // [rad]
    std::array<bool, kFingers> selected{};
    bool spread_selected = false;
};

struct MotionCounters {
    std::uint64_t bad_input = 0;    // non-finite grip position, or k_p not finite and > 0
    std::uint64_t glitches = 0;     // grip step above max_grip_step_m
    std::uint64_t force_stops = 0;  // ticks a finger was stopped at the force cap
};

class MotionMapper {
public:
    explicit MotionMapper(const MappingConfig& cfg) noexcept;

    // Start from the hand's measured joint angles; nothing selected, no grip reference yet.
    void reset(const std::array<double, kFingers>& finger_angles, double spread_angle) noexcept;

    // Every tick. kp [rad/m]; finger_force_n: F_si; may_close from coordinate(); force_cap_n: the
    // grasp cap, or the pre-contact cap during pre-contact.
    const FingerTargets& tick(const GripInput& grip, double kp,
                              const std::array<double, kFingers>& finger_force_n,
                              const std::array<bool, kFingers>& may_close, double force_cap_n) noexcept;

    const FingerTargets& targets() const noexcept { return out_; }
    const MotionCounters& counters() const noexcept { return counters_; }

private:
    MappingConfig cfg_;
    FingerTargets out_{};
    std::array<bool, 4> prev_buttons_{};
    double prev_x_ = 0.0, prev_z_ = 0.0;
    bool anchored_ = false;
    MotionCounters counters_{};
};

}  // namespace teleop::control
