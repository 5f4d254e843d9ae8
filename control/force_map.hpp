// Force feedback of §3.3: F_m = k_f * (sum F_si) / 3 (Eq. 12), F_si clamped below 15 N, on the
// Falcon z axis against the closing direction, limited to the Falcon's force. Note Eq. (12) makes
// the felt stiffness K_m = k_f * k_p * K_s, not (k_p / k_f) * K_s as Eq. (3) (docs/mapping.md).
#pragma once

#include <array>
#include <cstdint>

#include "control/config.hpp"

namespace teleop::control {

struct FalconForce {
    double fx = 0.0, fy = 0.0, fz = 0.0;  // N, Falcon frame
    double f_m = 0.0;                     // magnitude of Eq. (12) after the Falcon limit
};

struct ForceCounters {
    std::uint64_t bad_input = 0;       // non-finite finger force (taken as 0 for this tick)
    std::uint64_t finger_clamped = 0;  // an F_si above the 15 N clamp
    std::uint64_t falcon_limited = 0;  // F_m above the Falcon limit
};

class ForceMapper {
public:
    ForceMapper(const ForceConfig& force, const MappingConfig& mapping) noexcept;
    FalconForce tick(const std::array<double, kFingers>& finger_force_n) noexcept;
    const ForceCounters& counters() const noexcept { return counters_; }

private:
    ForceConfig cfg_;
    double close_sign_;
    ForceCounters counters_{};
};

}  // namespace teleop::control
