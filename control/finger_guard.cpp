#include "control/finger_guard.hpp"

#include <cmath>

namespace teleop::control {

namespace {
double clamp_to(double v, double lo, double hi) noexcept { return v < lo ? lo : (v > hi ? hi : v); }
}  // namespace

void FingerGuard::reset(const std::array<double, kGuardAxes>& angle) noexcept {
    for (int i = 0; i < kGuardAxes; ++i) {
        const auto u = static_cast<std::size_t>(i);
        const double a = std::isfinite(angle[u]) ? angle[u] : cfg_.q_min[u];
        applied_[u] = clamp_to(a, cfg_.q_min[u], cfg_.q_max[u]);
    }
    history_ = 0;  // a new session: no motion known yet
}

double FingerGuard::cap(bool precontact) const noexcept {
    const double c = precontact ? cfg_.precontact_cap_n : cfg_.grasp_cap_n;
    return c < cfg_.finger_clamp_n ? c : cfg_.finger_clamp_n;  // the 15 N clamp bounds every cap
}

double FingerGuard::guard_finger(int i, double t, double cap, const GuardCommand& cmd,
                                 const GuardReadings& in) noexcept {
    const auto u = static_cast<std::size_t>(i);
    const double prev = applied_[u];
    const double f = in.force[u];
    const bool at_cap = !(f < cap);  // NaN force counts as at the cap
    // Slower the nearer the cap: the force the filter and the servo have not caught up with yet
    // grows with the closing speed (docs/mapping.md: the overshoot bound).
    double close_rate = cfg_.max_rate[u];
    if (!at_cap && cfg_.approach_n_s_per_rad > 0.0) {
        const double near = (cap - f) / cfg_.approach_n_s_per_rad;
        if (near < close_rate) close_rate = near > cfg_.creep_rate ? near : cfg_.creep_rate;
    }
    const double up = close_rate * cfg_.tick_s, down = cfg_.max_rate[u] * cfg_.tick_s;
    if (t > prev + up) {
        t = prev + up;
        ++counters_.rate;
    } else if (t < prev - down) {
        t = prev - down;
        ++counters_.rate;
    }
    // Never further than where the drive sits when the finger pushes with the cap: the measured
    // (link) angle plus the drive's compliance at the cap. A set-point ahead of that (servo lag, a
    // step taken just under the cap) would squeeze past the cap whatever the filtered force says;
    // over the cap it is behind the drive, which backs off in proportion. At the cap (by the
    // filtered force, which does not depend on the compliance being right) nothing closes at all.
    // Pulling back is not rate limited.
    // Clearly over the cap (by more than the filtered force's noise) the set-point goes behind that
    // in proportion to the excess: the link recedes as the drive backs off, so aiming at the cap
    // itself would only approach it geometrically (a mode flip from a 7 N grasp to the 2 N
    // pre-contact took > 100 ms).
    const double excess = at_cap && std::isfinite(f) ? f - cap - cfg_.noise_margin_n : 0.0;
    const double aim = cap - (excess > 0.0 ? cfg_.overcap_gain * excess : 0.0);
    // The measured link angle is 1-2 ticks old (positions are read every second tick and collected
    // the next, docs/can-schedule.md). While the link closes that errs safe (it is further on now);
    // while a finger at or over its cap backs off (a cap just lowered) its link recedes, is already
    // behind the reading, and a set-point aimed from the reading presses harder than meant. So
    // there the link is taken to have moved on as much again as over the last two ticks: at 100 Hz
    // a grasp -> pre-contact flip otherwise left the true force +0.14 N over the 2 N cap 200 ms on.
    // Under the cap it is not applied: there the reading's age did no harm (the grasp cap held at
    // 6.896 N, 1-10 ms), and at 10 ms it cost trials (20 of 40 done instead of 32; docs/mapping.md).
    double q = in.angle[u];
    if (at_cap && history_ >= 2 && std::isfinite(q) && std::isfinite(angle_2_[u]) && angle_2_[u] > q) q -= angle_2_[u] - q;
    double limit = std::isfinite(q) ? q + aim * cfg_.compliance_rad_per_n : prev;
    if (at_cap && prev < limit) limit = prev;
    if (t > limit) {
        t = limit;
        ++counters_.force_cap;
    } else if (!cmd.may_close[u] && t > prev) {
        t = prev;  // §3.3: wait for the other selected fingers
        ++counters_.coordination;
    }
    return t;
}

const std::array<double, kGuardAxes>& FingerGuard::step(const GuardCommand& cmd, const GuardReadings& in) noexcept {
    bool finite = std::isfinite(cmd.k_p) && cmd.k_p > 0.0;
    for (double t : cmd.target) finite = finite && std::isfinite(t);
    if (!finite) ++counters_.rejected;  // hold: every axis keeps its applied set-point
    const double c = cap(cmd.precontact);
    for (int i = 0; i < kGuardAxes; ++i) {
        const auto u = static_cast<std::size_t>(i);
        double t = finite ? cmd.target[u] : applied_[u];
        if (t < cfg_.q_min[u] || t > cfg_.q_max[u]) {
            t = clamp_to(t, cfg_.q_min[u], cfg_.q_max[u]);
            ++counters_.range;
        }
        if (i == kSpreadAxis) {
            const double step = cfg_.max_rate[u] * cfg_.tick_s;  // no contact, no cap: range and rate
            if (t > applied_[u] + step || t < applied_[u] - step) {
                t = clamp_to(t, applied_[u] - step, applied_[u] + step);
                ++counters_.rate;
            }
        } else {
            t = clamp_to(guard_finger(i, t, c, cmd, in), cfg_.q_min[u], cfg_.q_max[u]);
        }
        applied_[u] = t;
    }
    angle_2_ = angle_1_;
    angle_1_ = in.angle;
    if (history_ < 2) ++history_;
    return applied_;
}

}  // namespace teleop::control
