// Kinematics: IK against the fact sheet's derived counts, IK/FK round trip over the workspace,
// Stamper's Jacobian against finite differences, FK non-convergence, force → commands.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "drivers/falcon/fk_tracker.hpp"
#include "drivers/falcon/force_map.hpp"
#include "drivers/falcon/kinematics.hpp"
// cmocka.h defines macros (fail, ...) that clash with Eigen and <iostream>: include it last.
#include "tests/support/cmocka.hpp"

using namespace teleop::falcon;

// The grid: an 80 mm cube centred at z = 0.12 m (the 4-inch spec cube is 102 mm, but its far
// corners at z ≥ 0.16 m are outside the mechanism's reach), 9 points per axis.
template <typename F>
static void for_grid(F&& f) {
    for (int i = 0; i < 9; ++i)
        for (int j = 0; j < 9; ++j)
            for (int k = 0; k < 9; ++k)
                f(Vec3(-0.04 + 0.01 * i, -0.04 + 0.01 * j, 0.08 + 0.01 * k));
}

static void ik_matches_fact_sheet_counts(void**) {
    const Geometry g;
    const double z[] = {0.110, 0.075, 0.175};
    const double counts[] = {-516, -1463, 1056};
    for (int n = 0; n < 3; ++n) {
        Vec3 th;
        assert_true(arm_angles(g, Vec3(0, 0, z[n]), th));
        for (int i = 0; i < 3; ++i) assert_true(std::fabs(theta_to_counts(th[i]) - counts[n]) < 1.0);
    }
    Vec3 th;
    assert_false(arm_angles(g, Vec3(0, 0, 0.30), th));  // out of reach is reported
    assert_false(arm_angles(g, Vec3(0.2, 0, 0.1), th));
}

static void encoder_scale(void**) {
    assert_true(std::fabs(kRadPerCount * 180 / kPi - 0.036435) < 1e-6);
    assert_true(std::fabs(encoder_to_theta(0) - 35 * kPi / 180) < 1e-12);
    assert_true(std::fabs(theta_to_counts(encoder_to_theta(-1234)) + 1234) < 1e-9);
}

static void ik_fk_round_trip_grid(void**) {
    const Geometry g;
    double worst = 0;
    int points = 0;
    Vec3 prev(0, 0, 0.11);
    for_grid([&](const Vec3& p) {
        Vec3 th;
        assert_true(arm_angles(g, p, th));  // every grid point is reachable
        // From the previous grid point (the driver's warm start) and from a cold start.
        for (const Vec3& guess : {prev, Vec3(0, 0, 0.11)}) {
            Vec3 out(9, 9, 9);
            const FkResult r = forward_kinematics(g, th, guess, out);
            assert_true(r.converged);
            assert_true(r.iterations <= 10);
            worst = std::fmax(worst, (out - p).norm());
        }
        prev = p;
        ++points;
    });
    assert_int_equal(points, 729);
    std::printf("# worst IK/FK round-trip error %.3g m\n", worst);
    assert_true(worst <= 0.05e-3);
}

static void fk_from_encoder_counts(void**) {
    // Through int16 quantisation the error is bounded by the encoder resolution, not by FK.
    const Geometry g;
    double worst = 0;
    for_grid([&](const Vec3& p) {
        Vec3 th;
        assert_true(arm_angles(g, p, th));
        Vec3 q;
        for (int i = 0; i < 3; ++i)
            q[i] = encoder_to_theta(static_cast<std::int16_t>(std::lround(theta_to_counts(th[i]))));
        Vec3 out;
        assert_true(forward_kinematics(g, q, p, out).converged);
        worst = std::fmax(worst, (out - p).norm());
    });
    std::printf("# worst error through encoder quantisation %.3g m\n", worst);
    assert_true(worst < 0.2e-3);
}

static void jacobian_matches_finite_differences(void**) {
    const Geometry g;
    double worst = 0;
    for_grid([&](const Vec3& p) {
        Mat3 J;
        assert_true(jacobian(g, p, J));
        for (int k = 0; k < 3; ++k) {
            const double h = 1e-6;
            Vec3 tp, tm;
            Vec3 dp = Vec3::Zero();
            dp[k] = h;
            assert_true(arm_angles(g, p + dp, tp));
            assert_true(arm_angles(g, p - dp, tm));
            const Vec3 fd = (tp - tm) / (2 * h);
            for (int i = 0; i < 3; ++i) {
                // relative to the row's scale so near-zero entries do not blow the ratio up
                const double scale = J.row(i).norm();
                worst = std::fmax(worst, std::fabs(J(i, k) - fd[i]) / scale);
            }
        }
    });
    std::printf("# worst Jacobian vs finite difference: %.3g (relative)\n", worst);
    assert_true(worst <= 0.01);
}

static void jacobian_third_column_is_not_sin2_theta2(void**) {
    // At the centre libnifalcon's sin²θ2 gives ≈10.29 m⁻¹ where the true value is ≈13.79.
    const Geometry g;
    Mat3 J;
    assert_true(jacobian(g, Vec3(0, 0, 0.11), J));
    for (int i = 0; i < 3; ++i) assert_true(std::fabs(J(i, 2) - 13.79) < 0.02);
}

static void fk_reports_non_convergence(void**) {
    const Geometry g;
    // Angles no pose can produce: legs pulled apart.
    const Vec3 impossible(2.5, -1.0, 0.3);
    Vec3 out(1, 2, 3);
    FkResult r = forward_kinematics(g, impossible, Vec3(0, 0, 0.11), out);
    assert_false(r.converged);
    assert_true(out == Vec3(1, 2, 3));  // untouched
    // An iteration cap too small to get there.
    Vec3 th;
    assert_true(arm_angles(g, Vec3(0.04, -0.03, 0.15), th));
    FkConfig tight;
    tight.max_iterations = 1;
    r = forward_kinematics(g, th, Vec3(-0.03, 0.03, 0.085), out, tight);
    assert_false(r.converged);
    assert_true(r.residual_rad > tight.tolerance_rad);
    // A guess outside the reach.
    r = forward_kinematics(g, th, Vec3(0, 0, 0.5), out);
    assert_false(r.converged);
}

static void fk_rejects_angles_a_turn_away(void**) {
    // Through t = tan(θ/2) an angle 2π away looks the same; the FK must not take it.
    const Geometry g;
    Vec3 th;
    assert_true(arm_angles(g, Vec3(0.01, 0.02, 0.12), th));
    Vec3 out(1, 2, 3);
    for (int i = 0; i < 3; ++i) {
        Vec3 q = th;
        q[i] += 2 * kPi;
        assert_false(forward_kinematics(g, q, Vec3(0, 0, 0.11), out).converged);
        assert_true(out == Vec3(1, 2, 3));
    }
}

static void tracker_follows_a_motion(void**) {
    // A 30 mm circle with a z swing at 1 m/s, 6000 ticks (past the 1024-tick re-anchoring of the
    // measured angles' cosines and sines): after the cold start every tick converges in the free
    // step plus one Newton step (the IK-residual tracker before needed 3), as exactly as one-shot.
    const Geometry g;
    FkTracker fk(g, FkConfig{});
    fk.reset(Vec3(0, 0, 0.11));
    double worst = 0, worst_j = 0;
    int worst_it = 0;
    for (int k = 0; k < 6000; ++k) {
        const double t = k * 5e-3;
        const Vec3 p(0.03 * std::cos(2 * kPi * t), 0.03 * std::sin(2 * kPi * t), 0.12 + 0.02 * std::sin(kPi * t));
        Vec3 th;
        assert_true(arm_angles(g, p, th));
        const FkResult r = fk.update(th);
        assert_true(r.converged);
        if (k > 0) worst_it = std::max(worst_it, r.iterations);
        worst = std::fmax(worst, (fk.position() - p).norm());
        // J and J⁻¹ kept for the force map are Stamper's Jacobian at the true point (the
        // tracker's J comes from the torus closure, not from the IK: 1.3e-9 here, 5.9e-9 before).
        Mat3 J;
        assert_true(jacobian(g, p, J));
        worst_j = std::fmax(worst_j, (J - fk.jacobian()).norm() / J.norm());
        assert_true((fk.jacobian() * fk.jacobian_inverse() - Mat3::Identity()).norm() < 1e-9);
    }
    std::printf("# tracker: worst round trip %.3g m, kept J vs J at the truth %.3g (relative), at most %d steps a tick\n",
                worst, worst_j, worst_it);
    assert_true(worst <= 1e-8);
    assert_true(worst_j <= 1e-8);
    assert_true(worst_it <= 2);
}

static void tracker_keeps_last_solution_on_failure(void**) {
    const Geometry g;
    FkTracker fk(g, FkConfig{});
    fk.reset(Vec3(0, 0, 0.11));
    Vec3 th;
    assert_true(arm_angles(g, Vec3(0.01, 0, 0.12), th));
    assert_true(fk.update(th).converged);
    const Vec3 kept = fk.position();
    assert_false(fk.update(Vec3(2.5, -1.0, 0.3)).converged);
    assert_false(fk.update(Vec3(NAN, 0, 0)).converged);
    assert_true(fk.position() == kept);
    assert_true(fk.solved());
    Vec3 th2;
    assert_true(arm_angles(g, Vec3(0.012, 0.001, 0.121), th2));
    assert_true(fk.update(th2).converged);  // and it picks up again
    assert_true((fk.position() - Vec3(0.012, 0.001, 0.121)).norm() < 1e-8);
}

static void force_commands_match_fact_sheet(void**) {
    const Geometry g;
    Mat3 J;
    assert_true(jacobian(g, Vec3(0, 0, 0.11), J));
    MotorCommands m;
    assert_true(force_to_commands(J, Vec3(0, 0, 1), ForceMapConfig{}, m));
    for (int i = 0; i < 3; ++i) assert_true(std::abs(m.motor[static_cast<std::size_t>(i)] + 242) <= 1);
    assert_true(force_to_commands(J, Vec3(1, 0, 0), ForceMapConfig{}, m));
    assert_true(std::abs(m.motor[0] + 155) <= 1 && std::abs(m.motor[1] - 527) <= 1 && std::abs(m.motor[2] + 372) <= 1);
    assert_false(m.saturated);
}

static void saturation_keeps_direction(void**) {
    const Geometry g;
    ForceMapConfig cfg;
    for_grid([&](const Vec3& p) {
        Mat3 J;
        assert_true(jacobian(g, p, J));
        const Vec3 F(30, -20, 45);  // far beyond what the motors give
        MotorCommands m;
        assert_true(force_to_commands(J, F, cfg, m));
        assert_true(m.saturated);
        int peak = 0;
        for (auto v : m.motor) peak = std::max(peak, std::abs(static_cast<int>(v)));
        assert_int_equal(peak, cfg.command_limit);
        const Vec3 back = commands_to_force(J, m.motor, cfg.command_scale);
        const double cosang = back.dot(F) / (back.norm() * F.norm());
        assert_true(cosang > 0.99999);
        assert_true(back.norm() < F.norm());
    });
    cfg.command_limit = 1000;  // configured range
    Mat3 J;
    assert_true(jacobian(g, Vec3(0, 0, 0.12), J));
    MotorCommands m;
    assert_true(force_to_commands(J, Vec3(0, 0, -10), cfg, m));
    for (auto v : m.motor) assert_true(std::abs(v) <= 1000);
}

static void bad_force_input(void**) {
    Mat3 J = Mat3::Zero();
    MotorCommands m;
    assert_false(force_to_commands(J, Vec3(1, 0, 0), ForceMapConfig{}, m));
    J = Mat3::Identity();
    assert_false(force_to_commands(J, Vec3(NAN, 0, 0), ForceMapConfig{}, m));
    for (auto v : m.motor) assert_int_equal(v, 0);
    ForceMapConfig bad;
    bad.command_limit = 40000;
    assert_true(validate(bad).find("command_limit") != std::string::npos);
    bad = ForceMapConfig{};
    bad.command_scale = -1;
    assert_false(validate(bad).empty());
    assert_true(validate(ForceMapConfig{}).empty());
}

static void commands_round_ties_to_even_and_refuse_non_finite(void**) {
    // The map's rounding is exact arithmetic, not a libm call: it must agree with std::nearbyint.
    ForceMapConfig cfg;
    cfg.command_scale = 1.0;
    const Mat3 minus_identity = -Mat3::Identity();  // raw command = F
    MotorCommands m;
    assert_true(force_to_commands_from_inverse(minus_identity, Vec3(2.5, -3.5, 0.5), cfg, m));
    assert_int_equal(m.motor[0], 2);
    assert_int_equal(m.motor[1], -4);
    assert_int_equal(m.motor[2], 0);
    for (int i = -40950; i <= 40950; i += 7) {
        const double v = i * 0.1 + 0.049999;
        assert_true(force_to_commands_from_inverse(minus_identity, Vec3(v, -v, 0.5 * v), cfg, m));
        assert_int_equal(m.motor[0], static_cast<int>(std::nearbyint(v)));
        assert_int_equal(m.motor[1], static_cast<int>(std::nearbyint(-v)));
        assert_int_equal(m.motor[2], static_cast<int>(std::nearbyint(0.5 * v)));
    }
    // A NaN or infinity anywhere, even times a zero force component: refused, zero commands.
    Mat3 bad = minus_identity;
    bad(2, 1) = NAN;
    assert_false(force_to_commands_from_inverse(bad, Vec3(1, 1, 0), cfg, m));
    for (auto v : m.motor) assert_int_equal(v, 0);
    bad(2, 1) = INFINITY;
    assert_false(force_to_commands_from_inverse(bad, Vec3(1, 1, 0), cfg, m));
    assert_false(force_to_commands_from_inverse(minus_identity, Vec3(0, INFINITY, 0), cfg, m));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(ik_matches_fact_sheet_counts),
        cmocka_unit_test(encoder_scale),
        cmocka_unit_test(ik_fk_round_trip_grid),
        cmocka_unit_test(fk_from_encoder_counts),
        cmocka_unit_test(jacobian_matches_finite_differences),
        cmocka_unit_test(jacobian_third_column_is_not_sin2_theta2),
        cmocka_unit_test(fk_reports_non_convergence),
        cmocka_unit_test(fk_rejects_angles_a_turn_away),
        cmocka_unit_test(tracker_follows_a_motion),
        cmocka_unit_test(tracker_keeps_last_solution_on_failure),
        cmocka_unit_test(force_commands_match_fact_sheet),
        cmocka_unit_test(saturation_keeps_direction),
        cmocka_unit_test(bad_force_input),
        cmocka_unit_test(commands_round_ties_to_even_and_refuse_non_finite),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
