// The motion-mapping coefficient: Eq. (9) k_p = alpha*K_s + C with the defaults of Eq. (14),
// clamped, and a scheduler that changes it only between grasps and ramps it, never steps it.
// Inside the code k_p is in rad/m; deg/m lives in MappingConfig only.
#pragma once

#include "control/config.hpp"

namespace teleop::control {

class KpLaw {
public:
    explicit KpLaw(const MappingConfig& cfg) noexcept : cfg_(cfg) {}
    // Eq. (9)/(14) on a paper-scale K_s, clamped to [kp_min, kp_max]; rad/m.
    double variable(double ks_paper) const noexcept;
    double constant() const noexcept { return cfg_.kp_constant(); }  // 400 deg/m (§3.2)

private:
    MappingConfig cfg_;
};

class KpScheduler {
public:
    KpScheduler(const MappingConfig& cfg, double tick_rate_hz) noexcept;

    // New target [rad/m], clamped to the configured range; takes effect when no grasp is going on.
    void request(double kp_target) noexcept;
    // Every tick. grasping: any finger in contact. Returns the k_p to use this tick.
    double tick(bool grasping) noexcept;

    double current() const noexcept { return current_; }
    double target() const noexcept { return target_; }
    bool ramping() const noexcept { return current_ != target_; }
    unsigned long rejected_requests() const noexcept { return rejected_; }

private:
    double kp_min_, kp_max_, ramp_ticks_;
    double current_, target_, step_ = 0.0;
    unsigned long rejected_ = 0;
};

}  // namespace teleop::control
