#include "drivers/falcon/kinematics.hpp"

#include <cmath>

namespace teleop::falcon {
namespace {

bool leg_ik(const Geometry& g, double cp, double sp, const Vec3& p, LegAngles& out) noexcept {
    // World point in the leg's (u, v, w) frame, shifted to the leg base (§5 step 1).
    const double u = p.x() * cp + p.y() * sp - g.r;
    const double v = -p.x() * sp + p.y() * cp - g.s;
    const double w = p.z();

    const double c3 = (v + g.f) / g.b;
    if (!(c3 > -1.0 && c3 < 1.0)) return false;
    const double s3 = std::sqrt(1.0 - c3 * c3);  // θ3 = arccos(c3) ∈ (0, π): the Falcon's branch

    // Closure of the leg in the u-w plane, as a quadratic in t = tan(θ1/2) (§5 step 3).
    const double L = g.d + g.e + g.b * s3;
    const double K = w * w + u * u + 2 * g.c * u + g.a * g.a + g.c * g.c - L * L;
    const double L0 = K - 2 * g.a * u - 2 * g.a * g.c;
    const double L1 = -4 * g.a * w;
    const double L2 = K + 2 * g.a * u + 2 * g.a * g.c;
    const double disc = L1 * L1 - 4 * L0 * L2;
    if (!(disc >= 0.0) || L2 == 0.0) return false;
    const double t = (-L1 - std::sqrt(disc)) / (2 * L2);
    const double c1 = (1 - t * t) / (1 + t * t), s1 = 2 * t / (1 + t * t);

    const double c2 = (u - g.a * c1 + g.c) / L;
    if (!(c2 >= -1.0 && c2 <= 1.0)) return false;
    out.theta1 = 2 * std::atan(t);
    out.theta2 = std::acos(c2);
    out.theta3 = std::acos(c3);
    out.c1 = c1;
    out.s1 = s1;
    out.c2 = c2;
    out.s2 = std::sqrt(1.0 - c2 * c2);  // θ2 ∈ [0, π]
    out.c3 = c3;
    out.s3 = s3;
    return true;
}

}  // namespace

bool inverse_kinematics(const Geometry& g, const Vec3& p, Legs& legs) noexcept {
    for (std::size_t i = 0; i < 3; ++i)
        if (!leg_ik(g, std::cos(g.phi[i]), std::sin(g.phi[i]), p, legs[i])) return false;
    return true;
}

bool arm_angles(const Geometry& g, const Vec3& p, Vec3& theta1) noexcept {
    Legs legs;
    if (!inverse_kinematics(g, p, legs)) return false;
    for (int i = 0; i < 3; ++i) theta1[i] = legs[static_cast<std::size_t>(i)].theta1;
    return true;
}

void jacobian(const Geometry& g, const Legs& legs, Mat3& J) noexcept {
    for (std::size_t i = 0; i < 3; ++i) {
        const LegAngles& l = legs[i];
        const double cp = std::cos(g.phi[i]), sp = std::sin(g.phi[i]);
        const double c2 = l.c2, s2 = l.s2, c3 = l.c3, s3 = l.s3;
        // Stamper eq. 4.11-4.13: third column sinθ2·sinθ3; sin(θ2 − θ1) expanded.
        const double ji = g.a * (s2 * l.c1 - c2 * l.s1) * s3;
        const int row = static_cast<int>(i);
        J(row, 0) = (c2 * s3 * cp - c3 * sp) / ji;
        J(row, 1) = (c3 * cp + c2 * s3 * sp) / ji;
        J(row, 2) = (s2 * s3) / ji;
    }
}

bool jacobian(const Geometry& g, const Vec3& p, Mat3& J) noexcept {
    Legs legs;
    if (!inverse_kinematics(g, p, legs)) return false;
    jacobian(g, legs, J);
    return J.allFinite();
}

bool invert(const Mat3& J, Mat3& inverse) noexcept {
    if (!J.allFinite()) return false;
    double det = 0;
    bool ok = false;
    // Singular relative to the matrix's own scale (J is in rad/m, entries ~10).
    const double scale = J.cwiseAbs().maxCoeff();
    J.computeInverseAndDetWithCheck(inverse, det, ok, 1e-9 * scale * scale * scale);
    return ok && inverse.allFinite();
}

FkResult forward_kinematics(const Geometry& g, const Vec3& theta1, const Vec3& guess, Vec3& p,
                            const FkConfig& cfg, Mat3* J_out) noexcept {
    FkResult res;
    Vec3 x = guess;
    Legs legs;
    if (!inverse_kinematics(g, x, legs)) {
        res.residual_rad = INFINITY;
        return res;
    }
    Vec3 th(legs[0].theta1, legs[1].theta1, legs[2].theta1);
    Vec3 err = theta1 - th;
    double norm = err.norm();
    while (norm > cfg.tolerance_rad && res.iterations < cfg.max_iterations) {
        ++res.iterations;
        Mat3 J, Jinv;
        jacobian(g, legs, J);
        if (!invert(J, Jinv)) break;
        Vec3 step = Jinv * err;
        const double len = step.norm();
        if (len > cfg.max_step_m) step *= cfg.max_step_m / len;
        double gain = 1.0;
        bool improved = false;
        for (int h = 0; h <= cfg.max_halvings; ++h, gain *= 0.5) {
            const Vec3 trial = x + gain * step;
            Legs tl;
            if (!inverse_kinematics(g, trial, tl)) continue;
            const Vec3 tth(tl[0].theta1, tl[1].theta1, tl[2].theta1);
            const Vec3 terr = theta1 - tth;
            const double tn = terr.norm();
            if (tn < norm) {
                x = trial;
                legs = tl;
                err = terr;
                norm = tn;
                improved = true;
                break;
            }
        }
        if (!improved) break;
    }
    res.residual_rad = norm;
    res.converged = norm <= cfg.tolerance_rad;
    if (res.converged) {
        p = x;
        if (J_out != nullptr) jacobian(g, legs, *J_out);
    }
    return res;
}

}  // namespace teleop::falcon
