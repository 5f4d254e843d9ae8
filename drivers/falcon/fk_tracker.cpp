#include "drivers/falcon/fk_tracker.hpp"

#include <cmath>

namespace teleop::falcon {
namespace {

// θ_a − θ_b from t_a = tan(θ_a/2), t_b = tan(θ_b/2): 2·atan2(t_a − t_b, 1 + t_a·t_b), exact for
// |θ_a − θ_b| < 2π. Near the solution the atan is its series (to x⁷, error below 1e-19 rad).
double angle_difference(double ta, double tb) noexcept {
    const double num = ta - tb, den = 1 + ta * tb;
    if (den > 0 && std::fabs(num) < 1e-2 * den) {
        const double x = num / den, x2 = x * x;
        return 2 * x * (1 - x2 * (1.0 / 3 - x2 * (1.0 / 5 - x2 * (1.0 / 7))));
    }
    return 2 * std::atan2(num, den);
}

}  // namespace

// tan(θ/2) of a measured angle. Between ticks an arm turns by a few encoder counts, so the new
// value follows from the old by the tangent addition formula with tan(Δθ/2) as its series (to
// x⁷; below 1e-19 for |Δθ/2| < 0.01): one division instead of a tan. Every 1024 updates, or
// after a larger jump, the tan is taken afresh, so rounding cannot accumulate (≈1e-14 at most).
void FkTracker::measure(int i, double theta) noexcept {
    if (theta == theta_meas_[i]) return;
    const double d = 0.5 * (theta - theta_meas_[i]);
    if (std::fabs(d) < 1e-2 && ++incremental_[i] < 1024) {
        const double d2 = d * d;
        const double tau = d * (1 + d2 * (1.0 / 3 + d2 * (2.0 / 15 + d2 * (17.0 / 315))));
        t_meas_[i] = (t_meas_[i] + tau) / (1 - t_meas_[i] * tau);
    } else {
        t_meas_[i] = std::tan(0.5 * theta);
        incremental_[i] = 0;
    }
    theta_meas_[i] = theta;
}

void FkTracker::reset(const Vec3& guess) noexcept {
    guess_ = guess;
    have_base_ = solved_ = inverse_ok_ = false;
}

bool FkTracker::settle_at(const Vec3& x, int legs) noexcept {
    x_ = x;
    base_ = legs;
    finish_legs(g_, legs_[base_]);
    falcon::jacobian(g_, frames_, legs_[base_], J_);
    inverse_ok_ = invert(J_, Jinv_);
    have_base_ = true;
    return inverse_ok_;
}

Vec3 FkTracker::residual(const Legs& legs) const noexcept {
    return Vec3(angle_difference(t_meas_[0], legs[0].t1), angle_difference(t_meas_[1], legs[1].t1),
                angle_difference(t_meas_[2], legs[2].t1));
}

FkResult FkTracker::update(const Vec3& theta1) noexcept {
    FkResult res;
    res.residual_rad = INFINITY;
    if (!have_base_ || !inverse_ok_) {
        // Cold start (or the last tick failed, or its solution sat on a singularity): from the
        // guess, or from the last solution.
        const Vec3 start = solved_ ? x_ : guess_;
        if (!leg_trig(g_, frames_, start, legs_[base_]) || !settle_at(start, base_)) {
            have_base_ = false;
            return res;
        }
    }
    // The IK's θ1 = 2·atan(t) lies in (−π, π), where t is one-to-one; an angle outside (or NaN)
    // cannot be matched, and through t it would alias to one 2π away.
    for (int i = 0; i < 3; ++i)
        if (!(std::fabs(theta1[i]) < kPi)) return res;
    for (int i = 0; i < 3; ++i) measure(i, theta1[i]);
    // Two leg buffers swap roles (kept point / trial): no copies of the legs in the loop.
    int at = base_;
    Vec3 x = x_;
    Vec3 err = residual(legs_[at]);
    const double tol2 = cfg_.tolerance_rad * cfg_.tolerance_rad;
    double norm2 = err.squaredNorm();
    const Mat3* inv = &Jinv_;  // the chord: J⁻¹ of the base point
    Mat3 fresh_inv;
    bool inv_at_x = true;
    while (norm2 > tol2 && res.iterations < cfg_.max_iterations) {
        ++res.iterations;
        Vec3 step = *inv * err;
        const double len2 = step.squaredNorm();
        bool full_step = true;
        if (len2 > cfg_.max_step_m * cfg_.max_step_m) {
            step *= cfg_.max_step_m / std::sqrt(len2);
            full_step = false;
        }
        double gain = 1.0, next2 = norm2;
        Legs& tl = legs_[1 - at];
        for (int h = 0; h <= cfg_.max_halvings; ++h, gain *= 0.5) {
            const Vec3 trial = x + gain * step;
            if (!leg_t(g_, frames_, trial, tl)) continue;
            const Vec3 terr = residual(tl);
            const double tn2 = terr.squaredNorm();
            if (tn2 < norm2) {
                full_step = full_step && h == 0;
                x = trial;
                at = 1 - at;
                err = terr;
                next2 = tn2;
                break;
            }
        }
        const bool improved = next2 < norm2;
        // A chord step that was cut short or did not cut the residual a hundredfold (1e4 in the
        // square): take Newton's own Jacobian (far from the solution the chord is no guide).
        const bool refresh = improved ? (!full_step || next2 > 1e-4 * norm2) : !inv_at_x;
        if (!improved && !refresh) break;
        if (improved) {
            norm2 = next2;
            inv_at_x = false;
        }
        if (refresh && norm2 > tol2) {
            finish_legs(g_, legs_[at]);
            Mat3 J;
            falcon::jacobian(g_, frames_, legs_[at], J);
            if (!invert(J, fresh_inv)) break;
            inv = &fresh_inv;
            inv_at_x = true;
        }
    }
    res.residual_rad = std::sqrt(norm2);
    res.converged = norm2 <= tol2;
    if (res.converged) {
        settle_at(x, at);
        solved_ = true;
    } else {
        have_base_ = false;  // the trials overwrote the kept legs: the next tick restarts from x_
    }
    return res;
}

FkResult forward_kinematics(const Geometry& g, const Vec3& theta1, const Vec3& guess, Vec3& p,
                            const FkConfig& cfg, Mat3* J_out) noexcept {
    FkTracker fk(g, cfg);
    fk.reset(guess);
    const FkResult r = fk.update(theta1);
    if (r.converged) {
        p = fk.position();
        if (J_out != nullptr) *J_out = fk.jacobian();
    }
    return r;
}

}  // namespace teleop::falcon
