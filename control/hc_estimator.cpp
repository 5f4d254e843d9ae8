#include "control/hc_estimator.hpp"

#include <cmath>
#include <limits>

namespace teleop::control {

HcEstimator::HcEstimator(const EstimatorConfig& cfg) noexcept
    : cfg_(cfg), m_(control::bank_size(cfg)), velocity_(cfg.velocity_window, cfg.tick_rate_hz) {
    if (m_ < 1) m_ = 1;
    if (m_ > kMaxBank) m_ = kMaxBank;
    const bool n_bank = cfg_.exponent_mode == ExponentMode::estimated;
    onset_bank_ = !n_bank && m_ > 1;
    axis_step_ = n_bank ? cfg_.n_step : (onset_bank_ ? cfg_.onset_offset_step : 0.0);
    for (int j = 0; j < m_; ++j) {
        const auto u = static_cast<std::size_t>(j);
        n_[u] = n_bank ? cfg_.n_min + j * cfg_.n_step : cfg_.assumed_n;
        offset_[u] = onset_bank_ ? cfg_.onset_offset_min + j * cfg_.onset_offset_step : 0.0;
    }
    reset();
}

void HcEstimator::reset() noexcept {
    const Eigen::Vector2d theta0(cfg_.k0, cfg_.lambda0);  // theta(0) = [1, 1] (§2.2)
    for (int j = 0; j < m_; ++j) {
        bank_[static_cast<std::size_t>(j)].reset(theta0, cfg_.p0);
        mu_sum_[static_cast<std::size_t>(j)].setZero();
    }
    phi_sum_ = 0.0;
    samples_ = 0;
    step_ticks_ = 0;
    velocity_.reset();
    total_ = cursor_ = stop_ = 0;
    in_contact_ = false;
    has_contact_angle_ = false;
}

void HcEstimator::begin_contact(double contact_angle) noexcept {
    if (!std::isfinite(contact_angle)) {
        ++counters_.bad_input;
        return;
    }
    // One contact angle per object: a re-touch after a contact-detector chatter or a second
    // squeeze of the same object keeps the first origin of x.
    const bool first = !has_contact_angle_;
    if (first) {
        contact_angle_ = contact_angle;
        has_contact_angle_ = true;
    }
    in_contact_ = true;
    ++counters_.contacts;
    if (first) {
        // Replay: the samples between the true touch and the detector's edge are the low-force
        // part of the loading, the part that places the touch and pins n. They are fed from the
        // history ring, at most replay_per_tick extra per tick, so no tick pays for all of them.
        const std::uint64_t back = total_ < static_cast<std::uint64_t>(cfg_.replay_ticks)
                                       ? total_ : static_cast<std::uint64_t>(cfg_.replay_ticks);
        cursor_ = total_ - back;
        step_ticks_ = 0;
        samples_ = 0;
        phi_sum_ = 0.0;
        for (int j = 0; j < m_; ++j) mu_sum_[static_cast<std::size_t>(j)].setZero();
    } else if (cursor_ >= stop_) {
        cursor_ = total_;  // a re-touch: from now on (the backlog, if any, is still being fed)
    }
}

void HcEstimator::end_contact() noexcept {
    if (in_contact_) stop_ = total_;
    in_contact_ = false;
}

namespace {

// x^n, with the exponents that occur most (Hertz 1.5, linear, quadratic) without a pow call.
inline double power(double x, double n) noexcept {
    if (n == 1.5) return x * std::sqrt(x);
    if (n == 1.0) return x;
    if (n == 2.0) return x * x;
    return std::pow(x, n);
}

}  // namespace

void HcEstimator::feed(double x, double x_dot, double torque) noexcept {
    if (onset_bank_) {
        // Each member has its own x = 0; Eq. (4) is hybrid (F = 0 for x < 0), so a member whose
        // contact angle is too late predicts no force where there is some, one too early predicts
        // force where there is none: all members see the same samples and compete fairly.
        for (int j = 0; j < m_; ++j) {
            const auto u = static_cast<std::size_t>(j);
            const double xj = x + offset_[u];
            const double xn = xj > 0.0 ? power(xj, n_[u]) : 0.0;
            mu_sum_[u] += Eigen::Vector2d(xn, xn * x_dot);  // mu of Eq. (5)
        }
    } else {
        // x^n for every n of the grid from two pow calls: n_j = n_0 + j*step.
        double xn = power(x, n_[0]);
        const double ratio = m_ > 1 ? std::pow(x, cfg_.n_step) : 1.0;
        for (int j = 0; j < m_; ++j) {
            mu_sum_[static_cast<std::size_t>(j)] += Eigen::Vector2d(xn, xn * x_dot);  // mu of Eq. (5)
            xn *= ratio;
        }
    }
    phi_sum_ += torque;  // phi = F
    ++samples_;
}

bool HcEstimator::run_step() noexcept {
    // The model is linear in theta, so the mean of a step's (mu, phi) pairs obeys it exactly:
    // averaging within the 10 ms step is an unbiased pre-filter that divides the noise variance by
    // the number of samples (docs/estimator.md).
    const double inv = 1.0 / samples_;
    const double phi = phi_sum_ * inv;
    bool ok = true, windup = false;
    for (int j = 0; j < m_; ++j) {
        const auto u = static_cast<std::size_t>(j);
        const Rls2::Result r = bank_[u].update(mu_sum_[u] * inv, phi, cfg_.forgetting, cfg_.p_trace_max);
        if (r == Rls2::Result::rejected_non_finite) ok = false;
        if (r == Rls2::Result::updated_windup_limited) windup = true;
        mu_sum_[u].setZero();
    }
    phi_sum_ = 0.0;
    samples_ = 0;
    if (windup) ++counters_.windup_limited;
    if (!ok) ++counters_.numeric_rejects;
    else ++counters_.updates;
    return ok;
}

TickStatus HcEstimator::tick(double joint_angle, double joint_torque) noexcept {
    if (!std::isfinite(joint_angle) || !std::isfinite(joint_torque)) {
        ++counters_.bad_input;
        return TickStatus::bad_input;
    }
    velocity_.push(joint_angle);
    history_[static_cast<std::size_t>(total_ % kMaxReplay)] = Past{joint_angle, velocity_.slope(), joint_torque};
    ++total_;
    const std::uint64_t limit = in_contact_ ? total_ : stop_;
    // The status of the last sample processed, except that an update anywhere in the batch wins.
    TickStatus st = TickStatus::idle;
    for (int budget = cfg_.replay_per_tick + 1; budget > 0 && cursor_ < limit; --budget) {
        const Past& p = history_[static_cast<std::size_t>(cursor_ % kMaxReplay)];
        if (cursor_ + 1 < total_) ++counters_.replayed;
        ++cursor_;
        const TickStatus s = process(p.angle, p.x_dot, p.torque);
        if (st != TickStatus::updated) st = s;
    }
    return st;
}

TickStatus HcEstimator::process(double joint_angle, double x_dot, double joint_torque) noexcept {
    const double x = joint_angle - contact_angle_;
    const bool boundary = ++step_ticks_ >= cfg_.update_period_ticks;
    TickStatus st = TickStatus::accumulating;
    // x ~ 0 guard. With the onset bank the samples just before the hint are the ones that place
    // the touch, so the gate opens at the earliest member's contact angle instead.
    const double gate = onset_bank_ ? -offset_[static_cast<std::size_t>(m_ - 1)] : cfg_.x_min;
    if (x < gate) {
        ++counters_.skipped_small_x;
        st = TickStatus::skipped_small_x;
    } else if (x_dot < -cfg_.unload_velocity) {
        ++counters_.skipped_unloading;
        st = TickStatus::skipped_unloading;
    } else if (cfg_.average_within_step || boundary) {
        feed(x, x_dot, joint_torque);
    }
    if (boundary) {
        step_ticks_ = 0;
        if (samples_ > 0) st = run_step() ? TickStatus::updated : TickStatus::rejected;
    }
    return st;
}

namespace {

// ln of a stiffness value and the variance of that ln at fixed n, from one bank member.
struct LnValue {
    double ln = 0.0;
    double var = 0.0;
    bool ok = false;
};

LnValue ln_k(const Rls2& b, double sigma2) {
    LnValue v;
    const double k = b.theta()(0);
    if (!(k > 0.0)) return v;
    v.ln = std::log(k);
    v.var = sigma2 * b.covariance()(0, 0) / (k * k);
    v.ok = true;
    return v;
}

// k_eq = tau_ref / x*, x* = (tau_ref/k)^(1/n)  =>  ln k_eq = (1 - 1/n) ln tau_ref + (1/n) ln k
LnValue ln_secant(const Rls2& b, double n, double tau_ref, double sigma2) {
    LnValue v = ln_k(b, sigma2);
    if (!v.ok) return v;
    v.ln = (1.0 - 1.0 / n) * std::log(tau_ref) + v.ln / n;
    v.var /= n * n;
    return v;
}

// Quadratic interpolation of ln values at offset d (grid steps) from the middle member, with the
// n-uncertainty propagated along the cost valley: var = var_fixed + (d ln/dn)^2 * var_n.
LnValue interpolate(const LnValue& m, const LnValue& z, const LnValue& p, double d, double step,
                    double var_n) {
    LnValue v;
    if (!(m.ok && z.ok && p.ok)) return z;
    const double slope = 0.5 * (p.ln - m.ln), second = p.ln - 2.0 * z.ln + m.ln;
    v.ln = z.ln + d * slope + 0.5 * d * d * second;
    const double dln_dn = (slope + d * second) / step;
    v.var = z.var + dln_dn * dln_dn * var_n;
    v.ok = true;
    return v;
}

}  // namespace

HcEstimate HcEstimator::estimate() const noexcept {
    HcEstimate out;
    out.target_rel_std = cfg_.converged_rel_std;
    const bool fixed = m_ < 3;
    int best = 0;
    for (int j = 1; j < m_; ++j)
        if (bank_[static_cast<std::size_t>(j)].data_cost() < bank_[static_cast<std::size_t>(best)].data_cost())
            best = j;
    const auto u = static_cast<std::size_t>(best);
    const Rls2& b = bank_[u];
    out.updates = b.updates();
    out.n = n_[u];
    out.k = b.theta()(0);
    out.lambda = b.theta()(1);
    const int params = fixed ? 2 : 3;
    const double dof = b.weight() - params;
    if (out.updates == 0 || dof <= 0.0) return out;
    const double sigma2 = b.data_cost() / dof;  // residual variance per update
    out.residual_rms = std::sqrt(sigma2);
    const double tau = cfg_.secant_torque;
    LnValue lk = ln_k(b, sigma2), ls = ln_secant(b, out.n, tau, sigma2);
    out.contact_angle = contact_angle_ - offset_[u];
    if (!fixed) {
        if (best == 0 || best == m_ - 1) {
            out.at_grid_edge = true;
        } else {
            const double jm = bank_[u - 1].data_cost(), j0 = b.data_cost(), jp = bank_[u + 1].data_cost();
            const double curv = jm - 2.0 * j0 + jp;  // > 0 at an interior minimum
            if (curv > 0.0) {
                const double d = 0.5 * (jm - jp) / curv;  // vertex offset in grid steps, |d| <= 0.5
                const double h = axis_step_;
                // cost(a) ~ cost_min + (a - a_hat)^2 * J''/2: one sigma where it rises by sigma^2
                const double var_a = 2.0 * sigma2 * h * h / curv;
                if (onset_bank_) {
                    out.contact_angle -= d * h;
                    out.onset_std = std::sqrt(var_a);
                } else {
                    out.n += d * h;
                    out.n_std = std::sqrt(var_a);
                }
                lk = interpolate(ln_k(bank_[u - 1], sigma2), lk, ln_k(bank_[u + 1], sigma2), d, h, var_a);
                ls = interpolate(ln_secant(bank_[u - 1], n_[u - 1], tau, sigma2), ls,
                                 ln_secant(bank_[u + 1], n_[u + 1], tau, sigma2), d, h, var_a);
                const double lam_m = bank_[u - 1].theta()(1), lam_p = bank_[u + 1].theta()(1);
                out.lambda += d * 0.5 * (lam_p - lam_m) + 0.5 * d * d * (lam_p - 2.0 * out.lambda + lam_m);
            }
        }
    }
    if (lk.ok) {
        out.k = std::exp(lk.ln);
        out.k_rel_std = std::sqrt(lk.var);
    }
    if (ls.ok) {
        out.k_secant = std::exp(ls.ln);
        out.k_secant_rel_std = std::sqrt(ls.var);
    }
    const bool secant = cfg_.measure == StiffnessMeasure::secant_at_torque;
    out.stiffness = secant ? out.k_secant : out.k;
    out.stiffness_rel_std = secant ? out.k_secant_rel_std : out.k_rel_std;
    out.confidence = stiffness_confidence(out.stiffness_rel_std, cfg_.converged_rel_std);
    out.usable = out.updates >= cfg_.min_updates && out.stiffness > 0.0 && std::isfinite(out.stiffness) &&
                 !out.at_grid_edge && out.stiffness_rel_std <= kUsableFactor * cfg_.converged_rel_std;
    out.converged = out.usable && out.stiffness_rel_std <= cfg_.converged_rel_std;
    return out;
}

}  // namespace teleop::control
