#include "control/motion_map.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::control {

MotionMapper::MotionMapper(const MappingConfig& cfg) noexcept : cfg_(cfg) {
    reset({0.0, 0.0, 0.0}, 0.0);
}

void MotionMapper::reset(const std::array<double, kFingers>& finger_angles, double spread_angle) noexcept {
    const double fmax = cfg_.finger_max_deg * kRadPerDeg, smax = cfg_.spread_max_deg * kRadPerDeg;
    for (int i = 0; i < kFingers; ++i) {
        const auto u = static_cast<std::size_t>(i);
        const double a = std::isfinite(finger_angles[u]) ? finger_angles[u] : 0.0;
        out_.finger[u] = std::clamp(a, 0.0, fmax);
        out_.selected[u] = false;
    }
    out_.spread = std::clamp(std::isfinite(spread_angle) ? spread_angle : 0.0, 0.0, smax);
    out_.spread_selected = false;
    prev_buttons_ = {};
    anchored_ = false;
}

const FingerTargets& MotionMapper::tick(const GripInput& grip, double kp,
                                        const std::array<double, kFingers>& finger_force_n,
                                        const std::array<bool, kFingers>& may_close,
                                        double force_cap_n) noexcept {
    // Buttons toggle on the press edge (§3.2: press to take control, press again to release).
    for (int b = 0; b < 4; ++b) {
        const auto u = static_cast<std::size_t>(b);
        if (grip.buttons[u] && !prev_buttons_[u]) {
            if (b == button_spread) out_.spread_selected = !out_.spread_selected;
            else out_.selected[u] = !out_.selected[u];
        }
        prev_buttons_[u] = grip.buttons[u];
    }
    if (!std::isfinite(grip.x) || !std::isfinite(grip.z) || !std::isfinite(kp) || !(kp > 0.0)) {
        ++counters_.bad_input;
        anchored_ = false;  // the next good sample is a new reference: no jump
        return out_;
    }
    if (!anchored_) {
        prev_x_ = grip.x;
        prev_z_ = grip.z;
        anchored_ = true;
        return out_;
    }
    const double dz = grip.z - prev_z_, dx = grip.x - prev_x_;
    prev_x_ = grip.x;
    prev_z_ = grip.z;
    if (std::fabs(dz) > cfg_.max_grip_step_m || std::fabs(dx) > cfg_.max_grip_step_m) {
        ++counters_.glitches;
        return out_;
    }
    const double fmax = cfg_.finger_max_deg * kRadPerDeg, smax = cfg_.spread_max_deg * kRadPerDeg;
    const double dtheta = cfg_.close_sign * kp * dz;  // Eq. (11); > 0 closes
    for (int i = 0; i < kFingers; ++i) {
        const auto u = static_cast<std::size_t>(i);
        if (!out_.selected[u]) continue;
        double d = dtheta;
        if (d > 0.0) {
            const bool at_cap = !(finger_force_n[u] < force_cap_n);  // NaN force counts as at the cap
            if (at_cap) ++counters_.force_stops;
            if (at_cap || !may_close[u]) d = 0.0;
        }
        out_.finger[u] = std::clamp(out_.finger[u] + d, 0.0, fmax);
    }
    if (out_.spread_selected) out_.spread = std::clamp(out_.spread + cfg_.spread_kp() * dx, 0.0, smax);
    return out_;
}

}  // namespace teleop::control
