// The FK's geometry and solution choice: each leg's reach is a torus (not a sphere, so no
// three-sphere closed form), the tori's other intersection (behind the base, knees folded the
// other way) is refused, angles whose tori meet only there are reported and the last solution
// kept, and the tracker's Jacobian, taken from the torus closure, matches finite differences of
// the IK.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "drivers/falcon/fk_tracker.hpp"
#include "drivers/falcon/kinematics.hpp"
// cmocka.h defines macros (fail, ...) that clash with Eigen and <iostream>: include it last.
#include "tests/support/cmocka.hpp"

using namespace teleop::falcon;

// The grid of test_falcon_kinematics: an 80 mm cube centred at z = 0.12 m, 9 points per axis.
template <typename F>
static void for_grid(F&& f) {
    for (int i = 0; i < 9; ++i)
        for (int j = 0; j < 9; ++j)
            for (int k = 0; k < 9; ++k) f(Vec3(-0.04 + 0.01 * i, -0.04 + 0.01 * j, 0.08 + 0.01 * k));
}

// Distance from leg i's knee, moved in by the effector offset (c in u, f in v), to the grip p:
// what a three-sphere model would hold constant.
static double knee_distance(const Geometry& g, const LegFrames& fr, const Vec3& p, double theta1, int i) {
    const std::size_t l = static_cast<std::size_t>(i);
    const double u = p.x() * fr.cos_phi[l] + p.y() * fr.sin_phi[l] - g.r;
    const double v = -p.x() * fr.sin_phi[l] + p.y() * fr.cos_phi[l] - g.s;
    const Vec3 d(u + g.c - g.a * std::cos(theta1), v + g.f, p.z() - g.a * std::sin(theta1));
    return d.norm();
}

// Bare Newton on the three tori (no branch check) from x: where they meet near it.
static Vec3 bare_intersection(const FkTracker& fk, Vec3 x) {
    LegClosure c;
    for (int it = 0; it < 80; ++it) {
        fk.closure(x, c);
        Mat3 Ginv;
        if (!invert(c.G, Ginv)) break;
        Vec3 s = -(Ginv * c.g);
        if (s.norm() > 0.02) s *= 0.02 / s.norm();
        x += s;
    }
    return x;
}

static void leg_reach_is_a_torus_not_a_sphere(void**) {
    const Geometry g;
    const LegFrames fr(g);
    double worst_torus = 0, dmin = 1, dmax = 0;
    for_grid([&](const Vec3& p) {
        Vec3 th;
        assert_true(arm_angles(g, p, th));
        FkTracker fk(g, FkConfig{});
        fk.reset(p);
        assert_true(fk.update(th).converged);
        LegClosure c;
        fk.closure(p, c);  // the true point, for the measured angles
        assert_true(c.valid);
        for (int i = 0; i < 3; ++i) {
            worst_torus = std::fmax(worst_torus, std::fabs(c.g[i]) / (2 * g.b));  // ≈ distance [m]
            const double d = knee_distance(g, fr, p, th[i], i);
            dmin = std::fmin(dmin, d);
            dmax = std::fmax(dmax, d);
        }
    });
    std::printf("# IK points off their torus by at most %.3g m; knee-to-grip distance %.5f..%.5f m (b = %.4f)\n",
                worst_torus, dmin, dmax, g.b);
    assert_true(worst_torus < 1e-12);
    // No sphere about the knee holds the grip: the distance moves by millimetres.
    assert_true(dmax - dmin > 3e-3);
    // Only with d + e = 0 would it be the sphere of radius b (the delta robot's closed form).
    Geometry flat;
    flat.d = flat.e = 0;
    const LegFrames ffr(flat);
    for_grid([&](const Vec3& p) {
        Vec3 th;
        if (!arm_angles(flat, p, th)) return;
        for (int i = 0; i < 3; ++i) assert_true(std::fabs(knee_distance(flat, ffr, p, th[i], i) - flat.b) < 1e-12);
    });
}

static void mirror_intersection_is_refused(void**) {
    // The three tori meet twice: at the grip, and behind the base with each knee folded the
    // other way (the two-solution choice of the sphere case). The tracker reports the first only.
    const Geometry g;
    const Vec3 p(0.01, 0.02, 0.12);
    Vec3 th;
    assert_true(arm_angles(g, p, th));
    FkTracker fk(g, FkConfig{});
    fk.reset(p);
    assert_true(fk.update(th).converged);
    const Vec3 mirror = bare_intersection(fk, Vec3(0, 0, -0.05));
    LegClosure c;
    fk.closure(mirror, c);
    std::printf("# the tori's other intersection: (%.4f, %.4f, %.4f) m\n", mirror.x(), mirror.y(), mirror.z());
    assert_true(c.g.norm() < 1e-15);  // it is an intersection of the three tori...
    assert_true(mirror.z() < 0);      // behind the base
    assert_false(c.valid);            // ...on the other branch
    for (int i = 0; i < 3; ++i) assert_true(c.g_theta[i] > 0);
    // From guesses along the way from there to the grip: the grip or nothing, never the mirror;
    // from every guess in front of the base (z ≥ 0.06 m), the grip.
    int found = 0;
    for (int k = 0; k <= 10; ++k) {
        const Vec3 guess = mirror + (p - mirror) * (k / 10.0);
        Vec3 out(9, 9, 9);
        const FkResult r = forward_kinematics(g, th, guess, out);
        if (r.converged) {
            assert_true((out - p).norm() < 1e-8);
            ++found;
        } else {
            assert_true(out == Vec3(9, 9, 9));
            assert_true(guess.z() < 0.06);
        }
    }
    std::printf("# %d of 11 guesses from the mirror point to the grip found the grip, none the mirror\n", found);
}

static void no_intersection_on_the_branch_is_reported(void**) {
    // Angles whose tori meet only on the other branch (no pose of the Falcon gives them): not
    // converged, the output untouched, the tracker keeps its last solution and picks up after.
    const Geometry g;
    for (const Vec3& bad : {Vec3(2.5, -1.0, 0.3), Vec3(-1.2, -1.2, -1.2)}) {
        Vec3 out(1, 2, 3);
        for (const Vec3& guess : {Vec3(0, 0, 0.11), Vec3(0.03, -0.03, 0.09), Vec3(-0.03, 0.02, 0.15)})
            assert_false(forward_kinematics(g, bad, guess, out).converged);
        assert_true(out == Vec3(1, 2, 3));
        FkTracker fk(g, FkConfig{});
        fk.reset(Vec3(0, 0, 0.11));
        Vec3 th;
        assert_true(arm_angles(g, Vec3(0.01, 0, 0.12), th));
        assert_true(fk.update(th).converged);
        const Vec3 kept = fk.position();
        const Mat3 kept_inv = fk.jacobian_inverse();
        const FkResult r = fk.update(bad);
        assert_false(r.converged);
        assert_true(r.residual_rad > FkConfig{}.tolerance_rad);
        assert_true(fk.position() == kept && fk.jacobian_inverse() == kept_inv && fk.solved());
        assert_true(fk.update(th).converged);
        assert_true((fk.position() - Vec3(0.01, 0, 0.12)).norm() < 1e-8);
    }
}

static void tracker_jacobian_matches_finite_differences(void**) {
    // The J the force map uses comes from the torus closure at the solution: against central
    // differences of the IK and against Stamper's formula at the true point.
    const Geometry g;
    double worst_fd = 0, worst_stamper = 0;
    for_grid([&](const Vec3& p) {
        Vec3 th;
        assert_true(arm_angles(g, p, th));
        Vec3 out;
        Mat3 J;
        assert_true(forward_kinematics(g, th, p + Vec3(1e-3, -1e-3, 1e-3), out, FkConfig{}, &J).converged);
        Mat3 S;
        assert_true(jacobian(g, p, S));
        worst_stamper = std::fmax(worst_stamper, (J - S).norm() / S.norm());
        for (int k = 0; k < 3; ++k) {
            const double h = 1e-6;
            Vec3 dp = Vec3::Zero();
            dp[k] = h;
            Vec3 tp, tm;
            assert_true(arm_angles(g, p + dp, tp) && arm_angles(g, p - dp, tm));
            const Vec3 fd = (tp - tm) / (2 * h);
            for (int i = 0; i < 3; ++i) worst_fd = std::fmax(worst_fd, std::fabs(J(i, k) - fd[i]) / J.row(i).norm());
        }
    });
    std::printf("# tracker J vs finite differences %.3g, vs Stamper's J at the truth %.3g (relative)\n", worst_fd,
                worst_stamper);
    assert_true(worst_fd < 1e-6);
    // The FK's 1e-7 rad tolerance bounds this; one-shot from 1.7 mm off: 2.2e-8 (the IK-residual
    // tracker before, whose J was Stamper's at its own solution: 7.9e-8).
    assert_true(worst_stamper < 5e-8);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(leg_reach_is_a_torus_not_a_sphere),
        cmocka_unit_test(mirror_intersection_is_refused),
        cmocka_unit_test(no_intersection_on_the_branch_is_reported),
        cmocka_unit_test(tracker_jacobian_matches_finite_differences),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
