#include "drivers/falcon/fk_tracker.hpp"

#include <cmath>

namespace teleop::falcon {
namespace {

// M·v written out: Eigen leaves this fixed-size product to an out-of-line loop here.
[[gnu::always_inline]] inline Vec3 mul(const Mat3& M, const Vec3& v) noexcept {
    return Vec3(M(0, 0) * v.x() + M(0, 1) * v.y() + M(0, 2) * v.z(), M(1, 0) * v.x() + M(1, 1) * v.y() + M(1, 2) * v.z(),
                M(2, 0) * v.x() + M(2, 1) * v.y() + M(2, 2) * v.z());
}

}  // namespace

// cos/sin of a measured arm angle, and its knee. Between ticks an arm turns by a few encoder
// counts, so the new pair follows from the old by the angle addition formulas with cos Δ and
// sin Δ as their series (to Δ⁶ and Δ⁷; the first term left out is below 1e-18 for |Δ| < 0.02):
// no libm call. Every 1024 updates, or after a larger jump, they are taken afresh, so rounding
// cannot accumulate (≈1e-13 at most).
void FkTracker::measure(int i, double theta) noexcept {
    if (theta == theta_meas_[i]) return;
    const double d = theta - theta_meas_[i];  // NaN on the first call: exact below
    if (std::fabs(d) < 0.02 && ++incremental_[i] < 1024) {
        const double d2 = d * d;
        const double cd = 1 - d2 * (1.0 / 2 - d2 * (1.0 / 24 - d2 * (1.0 / 720)));
        const double sd = d * (1 - d2 * (1.0 / 6 - d2 * (1.0 / 120 - d2 * (1.0 / 5040))));
        const double c = cos1_[i], s = sin1_[i];
        cos1_[i] = c * cd - s * sd;
        sin1_[i] = s * cd + c * sd;
    } else {
        cos1_[i] = std::cos(theta);
        sin1_[i] = std::sin(theta);
        incremental_[i] = 0;
    }
    theta_meas_[i] = theta;
    knee_u_[i] = g_.a * cos1_[i] - g_.c;
    knee_w_[i] = g_.a * sin1_[i];
}

// One leg, in its (u, v, w) frame (fact sheet §5 step 1), with the knee K = (a·cosθ1 − c, a·sinθ1)
// in the u–w plane (c folded in: the grip's offset from the shin attachment). The IK's closure
// reads ρ = d + e + b·sinθ3 and v + f = b·cosθ3, ρ the u–w distance from K to the grip, so
//   g = (ρ − (d + e))² + (v + f)² − b² = 0,
// the torus of tube radius b about the line through K parallel to v, centre circle d + e.
// Its gradient: ∂g/∂u = 2qU/ρ, ∂g/∂w = 2qW/ρ, ∂g/∂v = 2(v + f) with q = ρ − (d + e),
// (U, W) = grip − K; and ∂g/∂θ1 = (2q/ρ)·(U·a·sinθ1 − W·a·cosθ1). At a solution q = b·sinθ3,
// U/ρ = cosθ2, W/ρ = sinθ2, so ∂g/∂p = 2b·JF_i and ∂g/∂θ1 = −2b·JI_i: −(∂g/∂p)/(∂g/∂θ1) is
// Stamper's row JF_i/JI_i (eq. 4.11-4.13), computed from the same five numbers.
void FkTracker::closure(const Vec3& p, LegClosure& o) const noexcept {
    const double de = g_.d + g_.e, bb = g_.b * g_.b;
    bool ok = true;
    for (int i = 0; i < 3; ++i) {
        const std::size_t l = static_cast<std::size_t>(i);
        const double cp = frames_.cos_phi[l], sp = frames_.sin_phi[l];
        const double u = p.x() * cp + p.y() * sp - g_.r;
        const double vf = -p.x() * sp + p.y() * cp - g_.s + g_.f;
        const double U = u - knee_u_[i], W = p.z() - knee_w_[i];
        const double rho = std::sqrt(U * U + W * W);
        const double q = rho - de;
        const double k = 2 * q / rho;
        const double gu = k * U, gv = 2 * vf;
        const double gth = k * (U * knee_w_[i] - W * (knee_u_[i] + g_.c));
        o.g[i] = q * q + vf * vf - bb;
        o.G(i, 0) = gu * cp - gv * sp;
        o.G(i, 1) = gu * sp + gv * cp;
        o.G(i, 2) = k * W;
        o.g_theta[i] = gth;
        o.err[i] = o.g[i] / gth;
        // sinθ3 > 0 (q > 0) and the IK's root of θ1 (g_theta < 0; the other root, the knee
        // folded the other way, has g_theta > 0): the other intersections of the tori are refused.
        ok = ok & (q > 0.0) & (gth < 0.0);
    }
    o.valid = ok && std::isfinite(o.err.squaredNorm());
}

void FkTracker::reset(const Vec3& guess) noexcept {
    guess_ = guess;
    have_base_ = solved_ = inverse_ok_ = false;
}

bool FkTracker::settle_at(const Vec3& x, const LegClosure& at) noexcept {
    x_ = x;
    for (int i = 0; i < 3; ++i) J_.row(i) = at.G.row(i) * (-1.0 / at.g_theta[i]);
    inverse_ok_ = invert(J_, Jinv_);
    for (int i = 0; i < 3; ++i) theta_base_[i] = theta_meas_[i];
    have_base_ = solved_ = true;
    return inverse_ok_;
}

FkResult FkTracker::update(const Vec3& theta1) noexcept {
    FkResult res;
    res.residual_rad = INFINITY;
    // An arm cannot turn a full turn (its stops are well inside (−π, π)): an angle outside, or
    // NaN, is a bad reading; through cos/sin it would alias to one a turn away.
    for (int i = 0; i < 3; ++i)
        if (!(std::fabs(theta1[i]) < kPi)) return res;
    const bool warm = have_base_ && inverse_ok_;
    Vec3 x;
    int iterations = 0;
    if (warm) {
        // The free first step: J⁻¹ at the kept solution times the change of the angles.
        Vec3 step = mul(Jinv_, theta1 - theta_base_);
        const double len2 = step.squaredNorm();
        if (len2 > cfg_.max_step_m * cfg_.max_step_m) step *= cfg_.max_step_m / std::sqrt(len2);
        x = x_ + step;
        iterations = len2 > 0.0 ? 1 : 0;
    } else {
        // Cold start (or the last tick failed, or its solution sat on a singularity): from the
        // guess, or from the last solution, which must be within the mechanism's reach.
        x = solved_ ? x_ : guess_;
        Legs reach;
        if (!leg_t(g_, frames_, x, reach)) {
            have_base_ = false;
            return res;
        }
    }
    for (int i = 0; i < 3; ++i) measure(i, theta1[i]);
    // Two closure buffers swap roles (kept point / trial): no copies in the loop.
    LegClosure buf[2];
    int at = 0;
    closure(x, buf[at]);
    if (!buf[at].valid && iterations == 1) {  // the free step left the branch: from x_ itself
        x = x_;
        closure(x, buf[at]);
    }
    if (!buf[at].valid) {
        have_base_ = false;
        return res;
    }
    const double tol2 = cfg_.tolerance_rad * cfg_.tolerance_rad;
    double norm2 = buf[at].err.squaredNorm();
    while (norm2 > tol2 && iterations < cfg_.max_iterations) {
        ++iterations;
        // Newton on the three tori: G·Δx = −g, G from the evaluation just made.
        Mat3 Ginv;
        if (!invert(buf[at].G, Ginv)) break;
        Vec3 step = -mul(Ginv, buf[at].g);
        const double len2 = step.squaredNorm();
        if (len2 > cfg_.max_step_m * cfg_.max_step_m) step *= cfg_.max_step_m / std::sqrt(len2);
        LegClosure& trial = buf[1 - at];
        bool moved = false;
        double gain = 1.0;
        for (int h = 0; h <= cfg_.max_halvings; ++h, gain *= 0.5) {
            const Vec3 xt = x + gain * step;
            closure(xt, trial);
            const double tn2 = trial.err.squaredNorm();
            if (trial.valid && tn2 < norm2) {
                x = xt;
                at = 1 - at;
                norm2 = tn2;
                moved = true;
                break;
            }
        }
        if (!moved) break;
    }
    res.iterations = iterations;
    res.residual_rad = std::sqrt(norm2);
    res.converged = norm2 <= tol2;
    if (res.converged)
        settle_at(x, buf[at]);
    else
        have_base_ = false;  // the next tick restarts from x_, the last solution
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
