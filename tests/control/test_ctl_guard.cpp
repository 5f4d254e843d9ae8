// The slave's guard (control/finger_guard): range, rate, the force cap in force, coordination,
// refusal of non-finite commands, each counted by kind.
#include <cmath>
#include <limits>

#include "control/finger_guard.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop::control;

namespace {

FingerGuardConfig config() {
    FingerGuardConfig c;  // the defaults: 140 deg / 180 deg, 2.45 / 4.38 rad/s, 2 / 7 / 15 N
    return c;
}

GuardReadings at(double q, double f) {
    GuardReadings r;
    r.angle = {q, q, q, 0.5};
    r.force = {f, f, f};
    return r;
}

GuardCommand towards(double finger, double spread, bool precontact = false) {
    GuardCommand c;
    c.precontact = precontact;
    c.target = {finger, finger, finger, spread};
    c.k_p = 7.0;
    return c;
}

void clamps_to_the_joint_range(void**) {
    FingerGuard g(config());
    g.reset({3.0, -1.0, 1.0, 9.0});  // start-up readings out of range are clamped too
    assert_true(g.applied()[0] <= g.config().q_max[0] && g.applied()[1] >= 0.0 && g.applied()[3] <= g.config().q_max[3]);
    g.reset({1.0, 1.0, 1.0, 0.5});
    for (int i = 0; i < 5000; ++i) g.step(towards(-100.0, 50.0), at(1.0, 0.0));
    for (int a = 0; a < 3; ++a) assert_true(g.applied()[static_cast<std::size_t>(a)] == 0.0);
    assert_true(g.applied()[3] == g.config().q_max[3]);
    assert_true(g.counters().range > 0);
}

void limits_the_rate(void**) {
    FingerGuard g(config());
    g.reset({0.5, 0.5, 0.5, 0.5});
    const auto& a = g.step(towards(2.0, 0.0), at(0.5, 0.0));  // far from any force: the full rate
    assert_true(std::fabs(a[0] - (0.5 + 2.45e-3)) < 1e-12);
    assert_true(std::fabs(a[3] - (0.5 - 4.38e-3)) < 1e-12);
    assert_int_equal(g.counters().rate, 4);
    // opening is rate limited too (no force involved)
    g.reset({1.0, 1.0, 1.0, 0.5});
    g.step(towards(0.0, 0.5), at(1.0, 0.0));
    assert_true(std::fabs(g.applied()[1] - (1.0 - 2.45e-3)) < 1e-12);
}

void slows_near_the_cap(void**) {
    FingerGuard g(config());
    g.reset({0.5, 0.5, 0.5, 0.5});
    g.step(towards(2.0, 0.5, true), at(0.5, 1.7));  // 0.3 N under the 2 N cap: (2 - 1.7) / 1.5 = 0.2 rad/s
    assert_true(std::fabs(g.applied()[0] - (0.5 + 0.2e-3)) < 1e-12);
    g.reset({0.5, 0.5, 0.5, 0.5});
    g.step(towards(2.0, 0.5, true), at(0.5, 1.99));  // never slower than the creep rate
    assert_true(std::fabs(g.applied()[0] - (0.5 + 0.05e-3)) < 1e-12);
}

void never_ahead_of_the_finger_at_the_cap(void**) {
    FingerGuard g(config());
    const double c = g.config().compliance_rad_per_n;
    // A set-point left far ahead of the finger (the old bug: one step taken under the cap stayed).
    g.reset({1.2, 1.2, 1.2, 0.5});
    const auto& a = g.step(towards(1.2, 0.5), at(1.0, 7.0));  // at the 7 N grasp cap, asked to hold 1.2
    assert_true(std::fabs(a[0] - (1.0 + 7.0 * c)) < 1e-12);  // where the drive sits at 7 N: not beyond
    assert_int_equal(g.counters().force_cap, 3);
    // Pre-contact: the 2 N cap holds even though the grasp cap would not.
    g.reset({1.2, 1.2, 1.2, 0.5});
    g.step(towards(1.2, 0.5, true), at(1.0, 2.0));
    assert_true(std::fabs(g.applied()[0] - (1.0 + 2.0 * c)) < 1e-12);
    // Well over the cap: behind that, in proportion to the excess (2 N per N over cap + 0.3 N).
    g.reset({1.2, 1.2, 1.2, 0.5});
    g.step(towards(1.2, 0.5, true), at(1.0, 3.3));
    assert_true(std::fabs(g.applied()[0] - (1.0 + (2.0 - 2.0 * 1.0) * c)) < 1e-12);
    // At the cap nothing closes, even where the compliance would allow it; opening is free.
    g.reset({1.0, 1.0, 1.0, 0.5});
    g.step(towards(2.0, 0.5), at(1.0, 7.5));
    assert_true(g.applied()[0] <= 1.0);
    g.step(towards(0.9, 0.5), at(1.0, 7.5));
    assert_true(std::fabs(g.applied()[0] - (1.0 - 2.45e-3)) < 1e-12);
    // A NaN force counts as at the cap.
    g.reset({1.0, 1.0, 1.0, 0.5});
    GuardReadings r = at(1.0, 0.0);
    r.force[2] = std::nan("");
    g.step(towards(2.0, 0.5), r);
    assert_true(g.applied()[2] <= 1.0 && g.applied()[0] > 1.0);
}

void the_clamp_bounds_every_cap(void**) {
    FingerGuardConfig c = config();
    c.grasp_cap_n = 40.0;  // a cap configured above Eq. (12)'s 15 N clamp
    FingerGuard g(c);
    assert_true(g.cap(false) == 15.0);
    assert_true(g.cap(true) == 2.0);
}

void coordination_holds_a_touching_finger(void**) {
    FingerGuard g(config());
    g.reset({1.0, 1.0, 1.0, 0.5});
    GuardCommand cmd = towards(1.5, 0.5);
    cmd.may_close = {false, true, true};
    g.step(cmd, at(1.0, 1.0));
    assert_true(g.applied()[0] == 1.0 && g.applied()[1] > 1.0);
    assert_int_equal(g.counters().coordination, 1);
    cmd.target[0] = 0.5;  // opening is allowed
    g.step(cmd, at(1.0, 1.0));
    assert_true(g.applied()[0] < 1.0);
}

void refuses_non_finite_commands(void**) {
    FingerGuard g(config());
    g.reset({1.0, 1.0, 1.0, 0.5});
    const double inf = std::numeric_limits<double>::infinity();
    GuardCommand cmd = towards(1.5, 0.5);
    cmd.target[1] = std::nan("");
    g.step(cmd, at(1.0, 0.0));
    cmd = towards(1.5, inf);
    g.step(cmd, at(1.0, 0.0));
    cmd = towards(1.5, 0.5);
    cmd.k_p = std::nan("");
    g.step(cmd, at(1.0, 0.0));
    cmd.k_p = inf;
    g.step(cmd, at(1.0, 0.0));
    for (double a : g.applied()) assert_true(a == 1.0 || a == 0.5);  // held
    assert_int_equal(g.counters().rejected, 4);
    // ... and the cap still applies to a held set-point left ahead of the finger
    g.reset({1.2, 1.2, 1.2, 0.5});
    g.step(cmd, at(1.0, 7.0));
    assert_true(g.applied()[0] < 1.2);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(clamps_to_the_joint_range),   cmocka_unit_test(limits_the_rate),
        cmocka_unit_test(slows_near_the_cap),          cmocka_unit_test(never_ahead_of_the_finger_at_the_cap),
        cmocka_unit_test(the_clamp_bounds_every_cap),  cmocka_unit_test(coordination_holds_a_touching_finger),
        cmocka_unit_test(refuses_non_finite_commands),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
