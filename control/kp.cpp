#include "control/kp.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::control {

double KpLaw::variable(double ks_paper) const noexcept {
    if (!std::isfinite(ks_paper)) return constant();
    const double kp_deg = cfg_.alpha_deg_per_m * ks_paper + cfg_.c_deg_per_m;  // Eq. (9), (14)
    return std::clamp(kp_deg, cfg_.kp_min_deg_per_m, cfg_.kp_max_deg_per_m) * kRadPerDeg;
}

KpScheduler::KpScheduler(const MappingConfig& cfg, double tick_rate_hz) noexcept
    : kp_min_(cfg.kp_min()), kp_max_(cfg.kp_max()), ramp_ticks_(cfg.kp_ramp_s * tick_rate_hz),
      current_(cfg.kp_constant()), target_(cfg.kp_constant()) {}

void KpScheduler::request(double kp_target) noexcept {
    if (!std::isfinite(kp_target) || kp_target <= 0.0) {
        ++rejected_;
        return;
    }
    target_ = std::clamp(kp_target, kp_min_, kp_max_);
    // Linear ramp over the configured time from wherever k_p is now.
    step_ = ramp_ticks_ >= 1.0 ? std::fabs(target_ - current_) / ramp_ticks_ : std::fabs(target_ - current_);
}

double KpScheduler::tick(bool grasping) noexcept {
    // Changed only between grasps: during a grasp k_p holds, a pending ramp resumes afterwards.
    if (grasping || current_ == target_) return current_;
    if (std::fabs(target_ - current_) <= step_) current_ = target_;
    else current_ += target_ > current_ ? step_ : -step_;
    return current_;
}

}  // namespace teleop::control
