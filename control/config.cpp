#include "control/config.hpp"

#include <cmath>
#include <cstdio>

namespace teleop::control {
namespace {

std::string bad(const char* field, double value, const char* want) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "control config: %s = %g is invalid: %s", field, value, want);
    return buf;
}

bool finite_pos(double v) { return std::isfinite(v) && v > 0.0; }

}  // namespace

int bank_size(const EstimatorConfig& c) {
    if (c.exponent_mode == ExponentMode::estimated)
        return static_cast<int>(std::lround((c.n_max - c.n_min) / c.n_step)) + 1;
    if (c.onset_mode == OnsetMode::estimated)
        return static_cast<int>(std::lround((c.onset_offset_max - c.onset_offset_min) / c.onset_offset_step)) + 1;
    return 1;
}

std::string validate(const EstimatorConfig& c) {
    if (!finite_pos(c.tick_rate_hz)) return bad("estimator.tick_rate_hz", c.tick_rate_hz, "must be > 0");
    if (c.update_period_ticks < 1 || c.update_period_ticks > 1000)
        return bad("estimator.update_period_ticks", c.update_period_ticks, "must be 1..1000 ticks");
    if (!(c.forgetting > 0.9 && c.forgetting <= 1.0))
        return bad("estimator.forgetting", c.forgetting, "beta must be in (0.9, 1]");
    if (!std::isfinite(c.k0)) return bad("estimator.k0", c.k0, "must be finite");
    if (!std::isfinite(c.lambda0)) return bad("estimator.lambda0", c.lambda0, "must be finite");
    if (!finite_pos(c.p0)) return bad("estimator.p0", c.p0, "initial covariance must be > 0");
    if (!(std::isfinite(c.p_trace_max) && c.p_trace_max >= 2.0 * c.p0))
        return bad("estimator.p_trace_max", c.p_trace_max, "must be >= 2*p0 (trace of R(0))");
    if (!(std::isfinite(c.assumed_n) && c.assumed_n >= 0.5 && c.assumed_n <= 4.0))
        return bad("estimator.assumed_n", c.assumed_n, "must be in [0.5, 4]");
    if (!(std::isfinite(c.secant_torque) && c.secant_torque > 0.0 && c.secant_torque < 1.0))
        return bad("estimator.secant_torque", c.secant_torque, "must be in (0, 1) N*m");
    if (c.exponent_mode == ExponentMode::estimated) {
        if (!(std::isfinite(c.n_min) && c.n_min >= 0.5))
            return bad("estimator.n_min", c.n_min, "must be >= 0.5");
        if (!(std::isfinite(c.n_max) && c.n_max <= 4.0 && c.n_max > c.n_min))
            return bad("estimator.n_max", c.n_max, "must be in (n_min, 4]");
        if (!(std::isfinite(c.n_step) && c.n_step >= 0.01))
            return bad("estimator.n_step", c.n_step, "must be >= 0.01");
        const int m = bank_size(c);
        if (m < 3 || m > kMaxBank)
            return bad("estimator.n_step", c.n_step,
                       "(n_max - n_min)/n_step + 1 must give 3..32 bank filters");
    }
    if (c.replay_ticks < 0 || c.replay_ticks > kMaxReplay - 124)
        return bad("estimator.replay_ticks", c.replay_ticks, "must be 0..900 ticks");
    if (c.replay_per_tick < 8 || c.replay_per_tick > 200)
        return bad("estimator.replay_per_tick", c.replay_per_tick,
                   "must be 8..200 (the backlog must catch up before the history ring wraps)");
    if (c.exponent_mode == ExponentMode::estimated && c.onset_mode == OnsetMode::estimated)
        return bad("estimator.onset_mode", 1,
                   "estimate either n (exponent_mode) or the contact angle (onset_mode), not both");
    if (c.onset_mode == OnsetMode::estimated) {
        if (!(std::isfinite(c.onset_offset_min) && c.onset_offset_min > -0.2 && c.onset_offset_min <= 0.0))
            return bad("estimator.onset_offset_min", c.onset_offset_min, "must be in (-0.2, 0] rad");
        if (!(std::isfinite(c.onset_offset_max) && c.onset_offset_max > c.onset_offset_min &&
              c.onset_offset_max <= 0.5))
            return bad("estimator.onset_offset_max", c.onset_offset_max, "must be in (onset_offset_min, 0.5] rad");
        if (!(std::isfinite(c.onset_offset_step) && c.onset_offset_step >= 1e-4))
            return bad("estimator.onset_offset_step", c.onset_offset_step, "must be >= 1e-4 rad");
        const int m = bank_size(c);
        if (m < 3 || m > kMaxBank)
            return bad("estimator.onset_offset_step", c.onset_offset_step,
                       "(onset_offset_max - onset_offset_min)/onset_offset_step + 1 must give 3..32 filters");
    }
    if (c.velocity_window < 2 || c.velocity_window > 64)
        return bad("estimator.velocity_window", c.velocity_window, "must be 2..64 ticks");
    if (!(std::isfinite(c.x_min) && c.x_min >= 0.0 && c.x_min < 0.5))
        return bad("estimator.x_min", c.x_min, "must be in [0, 0.5) rad");
    if (!(std::isfinite(c.unload_velocity) && c.unload_velocity >= 0.0))
        return bad("estimator.unload_velocity", c.unload_velocity, "must be >= 0 rad/s");
    if (c.min_updates < 4) return bad("estimator.min_updates", c.min_updates, "must be >= 4");
    if (!finite_pos(c.converged_rel_std))
        return bad("estimator.converged_rel_std", c.converged_rel_std, "must be > 0");
    return {};
}

std::string validate(const ContactConfig& c) {
    if (c.filter_window < 1 || c.filter_window > 64)
        return bad("contact.filter_window", c.filter_window, "must be 1..64 ticks");
    if (!finite_pos(c.on_torque)) return bad("contact.on_torque", c.on_torque, "must be > 0 N*m");
    if (!(std::isfinite(c.off_torque) && c.off_torque >= 0.0 && c.off_torque < c.on_torque))
        return bad("contact.off_torque", c.off_torque, "must be in [0, on_torque) for hysteresis");
    return {};
}

std::string validate(const MappingConfig& c) {
    if (!finite_pos(c.kp_constant_deg_per_m))
        return bad("mapping.kp_constant_deg_per_m", c.kp_constant_deg_per_m, "must be > 0");
    if (!std::isfinite(c.alpha_deg_per_m))
        return bad("mapping.alpha_deg_per_m", c.alpha_deg_per_m, "must be finite");
    if (!std::isfinite(c.c_deg_per_m)) return bad("mapping.c_deg_per_m", c.c_deg_per_m, "must be finite");
    if (!finite_pos(c.kp_min_deg_per_m))
        return bad("mapping.kp_min_deg_per_m", c.kp_min_deg_per_m, "must be > 0");
    if (!(std::isfinite(c.kp_max_deg_per_m) && c.kp_max_deg_per_m >= c.kp_min_deg_per_m))
        return bad("mapping.kp_max_deg_per_m", c.kp_max_deg_per_m, "must be >= kp_min_deg_per_m");
    if (c.kp_constant_deg_per_m < c.kp_min_deg_per_m || c.kp_constant_deg_per_m > c.kp_max_deg_per_m)
        return bad("mapping.kp_constant_deg_per_m", c.kp_constant_deg_per_m,
                   "must lie inside [kp_min_deg_per_m, kp_max_deg_per_m]");
    if (!(std::isfinite(c.kp_ramp_s) && c.kp_ramp_s >= 0.0))
        return bad("mapping.kp_ramp_s", c.kp_ramp_s, "must be >= 0 s");
    if (!finite_pos(c.ks_paper_per_si))
        return bad("mapping.ks_paper_per_si", c.ks_paper_per_si, "K_s scale must be > 0");
    if (!finite_pos(c.spread_kp_deg_per_m))
        return bad("mapping.spread_kp_deg_per_m", c.spread_kp_deg_per_m, "must be > 0");
    if (c.close_sign != 1.0 && c.close_sign != -1.0)
        return bad("mapping.close_sign", c.close_sign, "must be +1 or -1");
    if (!(std::isfinite(c.finger_max_deg) && c.finger_max_deg > 0.0 && c.finger_max_deg <= 140.0))
        return bad("mapping.finger_max_deg", c.finger_max_deg, "must be in (0, 140] deg");
    if (!(std::isfinite(c.spread_max_deg) && c.spread_max_deg > 0.0 && c.spread_max_deg <= 180.0))
        return bad("mapping.spread_max_deg", c.spread_max_deg, "must be in (0, 180] deg");
    if (!finite_pos(c.max_grip_step_m) || c.max_grip_step_m > 0.1)
        return bad("mapping.max_grip_step_m", c.max_grip_step_m, "must be in (0, 0.1] m");
    return {};
}

std::string validate(const ForceConfig& c) {
    if (!finite_pos(c.k_f)) return bad("force.k_f", c.k_f, "must be > 0");
    if (!finite_pos(c.finger_force_clamp_n))
        return bad("force.finger_force_clamp_n", c.finger_force_clamp_n, "must be > 0 N");
    if (!(c.falcon_force_limit_n > 0.0))  // the ceiling is the device's (rt/config checks it)
        return bad("force.falcon_force_limit_n", c.falcon_force_limit_n, "must be > 0 N");
    if (!finite_pos(c.grasp_cap_n) || c.grasp_cap_n > c.finger_force_clamp_n)
        return bad("force.grasp_cap_n", c.grasp_cap_n, "must be in (0, finger_force_clamp_n]");
    if (!finite_pos(c.precontact_cap_n) || c.precontact_cap_n > c.grasp_cap_n)
        return bad("force.precontact_cap_n", c.precontact_cap_n, "must be in (0, grasp_cap_n]");
    if (c.feedback_window < 1 || c.feedback_window > 64)
        return bad("force.feedback_window", c.feedback_window, "must be in [1, 64] ticks");
    return {};
}

std::string validate(const PreContactConfig& c) {
    if (!finite_pos(c.tick_rate_hz)) return bad("precontact.tick_rate_hz", c.tick_rate_hz, "must be > 0");
    if (!finite_pos(c.approach_timeout_s))
        return bad("precontact.approach_timeout_s", c.approach_timeout_s, "must be > 0 s");
    if (!finite_pos(c.hold_s)) return bad("precontact.hold_s", c.hold_s, "must be > 0 s");
    if (!finite_pos(c.abort_force_n)) return bad("precontact.abort_force_n", c.abort_force_n, "must be > 0 N");
    if (!finite_pos(c.release_timeout_s))
        return bad("precontact.release_timeout_s", c.release_timeout_s, "must be > 0 s");
    if (!(std::isfinite(c.contact_lost_grace_s) && c.contact_lost_grace_s >= 0.0 &&
          c.contact_lost_grace_s < c.hold_s))
        return bad("precontact.contact_lost_grace_s", c.contact_lost_grace_s, "must be in [0, hold_s) s");
    if (!(std::isfinite(c.cap_ramp_s) && c.cap_ramp_s >= 0.0 && c.cap_ramp_s <= c.hold_s))
        return bad("precontact.cap_ramp_s", c.cap_ramp_s, "must be in [0, hold_s] s");
    if (!(std::isfinite(c.ramp_from_n) && c.ramp_from_n >= 0.0))
        return bad("precontact.ramp_from_n", c.ramp_from_n, "must be >= 0 N");
    return {};
}

std::string validate(const ControlConfig& c) {
    for (const std::string& e : {validate(c.estimator), validate(c.contact), validate(c.mapping),
                                 validate(c.force), validate(c.precontact)})
        if (!e.empty()) return e;
    if (c.precontact.abort_force_n < c.force.precontact_cap_n)
        return bad("precontact.abort_force_n", c.precontact.abort_force_n,
                   "must be >= force.precontact_cap_n (fingers stop at the cap before aborting)");
    return {};
}

}  // namespace teleop::control
