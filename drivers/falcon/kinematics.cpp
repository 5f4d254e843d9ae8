#include "drivers/falcon/kinematics.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::falcon {
namespace {

// What leg_t leaves (t = tan(θ1/2), θ3 as cosine and sine, u + c and L = d + e + b·sinθ3) →
// θ1 and θ2 as cosine and sine. The reach check on θ2 was done in leg_t without dividing
// (|cosθ2| ≤ 1 multiplied through by L·(1 + t²)).
[[gnu::always_inline]] inline void leg_finish(const Geometry& g, LegAngles& l) noexcept {
    const double inv = 1.0 / (1 + l.t1 * l.t1);
    l.c1 = (1 - l.t1 * l.t1) * inv;
    l.s1 = 2 * l.t1 * inv;
    l.c2 = std::clamp((l.uc - g.a * l.c1) / l.reach, -1.0, 1.0);  // checked in leg_t
    l.s2 = std::sqrt(1.0 - l.c2 * l.c2);                          // θ2 ∈ [0, π]
}

}  // namespace

LegFrames::LegFrames(const Geometry& g) noexcept {
    for (std::size_t i = 0; i < 3; ++i) {
        cos_phi[i] = std::cos(g.phi[i]);
        sin_phi[i] = std::sin(g.phi[i]);
    }
}

bool leg_t(const Geometry& g, const LegFrames& fr, const Vec3& p, Legs& legs) noexcept {
    // The three legs at once, without early exits, so their chains of square roots and divisions
    // overlap; the reach checks are combined at the end.
    const double inv_b = 1.0 / g.b, de = g.d + g.e, two_a = 2 * g.a;
    const double k0 = g.a * g.a + g.c * g.c, two_ac = 2 * g.a * g.c, w = p.z();
    bool ok = true;
    for (std::size_t i = 0; i < 3; ++i) {
        // World point in the leg's (u, v, w) frame, shifted to the leg base (§5 step 1).
        const double cp = fr.cos_phi[i], sp = fr.sin_phi[i];
        const double u = p.x() * cp + p.y() * sp - g.r;
        const double v = -p.x() * sp + p.y() * cp - g.s;
        const double c3 = (v + g.f) * inv_b;
        // θ3 ∈ (0, π): the Falcon's branch. Out-of-reach arguments are clamped here (a ternary, not
        // std::fmax, which is a libm call) and flagged below.
        const double s3sq = 1.0 - c3 * c3;
        const double s3 = std::sqrt(s3sq > 0.0 ? s3sq : 0.0);
        // Closure of the leg in the u-w plane, as a quadratic in t = tan(θ1/2) (§5 step 3).
        const double L = de + g.b * s3;
        const double K = w * w + u * u + 2 * g.c * u + k0 - L * L;
        const double L0 = K - two_a * u - two_ac;
        const double L1 = -2 * two_a * w;
        const double L2 = K + two_a * u + two_ac;
        const double disc = L1 * L1 - 4 * L0 * L2;
        const double t = (-L1 - std::sqrt(disc > 0.0 ? disc : 0.0)) / (2 * L2);
        // cosθ2 = (u + c − a·cosθ1)/L with cosθ1 = (1 − t²)/(1 + t²) must lie in [−1, 1].
        const double tt = 1 + t * t;
        const double c2L = (u + g.c) * tt - g.a * (1 - t * t);
        ok = ok & (c3 > -1.0) & (c3 < 1.0) & (disc >= 0.0) & (L2 != 0.0) & (std::fabs(c2L) <= L * tt);
        LegAngles& out = legs[i];
        out.theta1 = out.theta2 = out.theta3 = NAN;
        out.t1 = t;
        out.c3 = c3;
        out.s3 = s3;
        out.uc = u + g.c;
        out.reach = L;
    }
    return ok;
}

void finish_legs(const Geometry& g, Legs& legs) noexcept {
    for (LegAngles& l : legs) leg_finish(g, l);
}

bool leg_trig(const Geometry& g, const LegFrames& fr, const Vec3& p, Legs& legs) noexcept {
    if (!leg_t(g, fr, p, legs)) return false;
    finish_legs(g, legs);
    return true;
}

bool inverse_kinematics(const Geometry& g, const Vec3& p, Legs& legs) noexcept {
    if (!leg_trig(g, LegFrames(g), p, legs)) return false;
    for (LegAngles& l : legs) {
        l.theta1 = 2 * std::atan(l.t1);
        l.theta2 = std::acos(l.c2);
        l.theta3 = std::acos(l.c3);
    }
    return true;
}

bool arm_angles(const Geometry& g, const Vec3& p, Vec3& theta1) noexcept {
    Legs legs;
    if (!inverse_kinematics(g, p, legs)) return false;
    for (int i = 0; i < 3; ++i) theta1[i] = legs[static_cast<std::size_t>(i)].theta1;
    return true;
}

void jacobian(const Geometry& g, const LegFrames& fr, const Legs& legs, Mat3& J) noexcept {
    for (std::size_t i = 0; i < 3; ++i) {
        const LegAngles& l = legs[i];
        const double cp = fr.cos_phi[i], sp = fr.sin_phi[i];
        const double c2 = l.c2, s2 = l.s2, c3 = l.c3, s3 = l.s3;
        // Stamper eq. 4.11-4.13: third column sinθ2·sinθ3; sin(θ2 − θ1) expanded.
        const double inv_ji = 1.0 / (g.a * (s2 * l.c1 - c2 * l.s1) * s3);
        const int row = static_cast<int>(i);
        J(row, 0) = (c2 * s3 * cp - c3 * sp) * inv_ji;
        J(row, 1) = (c3 * cp + c2 * s3 * sp) * inv_ji;
        J(row, 2) = (s2 * s3) * inv_ji;
    }
}

void jacobian(const Geometry& g, const Legs& legs, Mat3& J) noexcept { jacobian(g, LegFrames(g), legs, J); }

bool jacobian(const Geometry& g, const Vec3& p, Mat3& J) noexcept {
    const LegFrames fr(g);
    Legs legs;
    if (!leg_trig(g, fr, p, legs)) return false;
    jacobian(g, fr, legs, J);
    return J.allFinite();
}

bool invert(const Mat3& J, Mat3& inverse) noexcept {
    // Cofactors by hand (Eigen's generic path checks and copies more than a 3×3 needs).
    const double c00 = J(1, 1) * J(2, 2) - J(1, 2) * J(2, 1);
    const double c01 = J(1, 2) * J(2, 0) - J(1, 0) * J(2, 2);
    const double c02 = J(1, 0) * J(2, 1) - J(1, 1) * J(2, 0);
    const double det = J(0, 0) * c00 + J(0, 1) * c01 + J(0, 2) * c02;
    // Singular relative to the matrix's own scale (J is in rad/m, entries ~10). The sum of the
    // magnitudes carries any NaN or infinity in J (a max would drop a NaN).
    double scale = 0, sum = 0;
    for (int i = 0; i < 9; ++i) {
        const double a = std::fabs(J.data()[i]);
        sum += a;
        scale = a > scale ? a : scale;
    }
    if (!std::isfinite(sum) || !(std::fabs(det) > 1e-9 * scale * scale * scale)) return false;
    const double k = 1.0 / det;
    inverse(0, 0) = c00 * k;
    inverse(1, 0) = c01 * k;
    inverse(2, 0) = c02 * k;
    inverse(0, 1) = (J(0, 2) * J(2, 1) - J(0, 1) * J(2, 2)) * k;
    inverse(1, 1) = (J(0, 0) * J(2, 2) - J(0, 2) * J(2, 0)) * k;
    inverse(2, 1) = (J(0, 1) * J(2, 0) - J(0, 0) * J(2, 1)) * k;
    inverse(0, 2) = (J(0, 1) * J(1, 2) - J(0, 2) * J(1, 1)) * k;
    inverse(1, 2) = (J(0, 2) * J(1, 0) - J(0, 0) * J(1, 2)) * k;
    inverse(2, 2) = (J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0)) * k;
    return std::isfinite(k);  // finite J and a finite 1/det: every entry is finite
}

}  // namespace teleop::falcon
