// Contact by strain-gauge threshold with hysteresis, and the §3.3 coordination in every order.
#include <cmath>
#include <cstdio>
#include <random>

#include "control/contact.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop::control;
using Edge = ContactDetector::Edge;

namespace {

void hysteresis(void**) {
    ContactConfig cfg;
    cfg.filter_window = 1;  // raw thresholds: on 0.04, off 0.02 N*m
    cfg.on_torque = 0.04;
    cfg.off_torque = 0.02;
    ContactDetector d(cfg);
    assert_true(d.update(0.03, 0.10) == Edge::none);
    assert_false(d.in_contact());
    assert_true(d.update(0.041, 0.11) == Edge::touched);
    assert_true(d.in_contact());
    assert_true(std::fabs(d.contact_angle() - 0.11) < 1e-12);  // never quiet: the touch angle
    assert_true(d.update(0.03, 0.12) == Edge::none);   // between the thresholds: still in contact
    assert_true(d.update(0.021, 0.12) == Edge::none);
    assert_true(d.in_contact());
    assert_true(d.update(0.019, 0.12) == Edge::released);
    assert_true(d.update(0.035, 0.12) == Edge::none);  // back between: still released
    assert_false(d.in_contact());
    assert_int_equal(static_cast<int>(d.touches()), 1);
}

void contact_angle_is_last_quiet_angle(void**) {
    ContactConfig cfg;
    cfg.filter_window = 1;
    cfg.on_torque = 0.04;
    cfg.off_torque = 0.02;
    ContactDetector d(cfg);
    d.update(0.0, 0.50);
    d.update(0.01, 0.51);   // still below off_torque: candidate
    d.update(0.03, 0.52);   // between the thresholds: not a candidate
    assert_true(d.update(0.05, 0.53) == Edge::touched);
    assert_true(std::fabs(d.contact_angle() - 0.51) < 1e-12);
}

// Noise of the strain gauge alone (sigma 0.02 N*m, no load) must not look like contact: with the
// default 20-tick filter (10 fresh strain samples) a false touch is a > 6-sigma event.
void noise_alone_is_not_contact(void**) {
    ContactDetector d{ContactConfig{}};
    std::mt19937_64 rng(11);
    std::normal_distribution<double> n(0.0, 0.02);
    for (int i = 0; i < 60000; ++i) d.update(n(rng), 0.3);
    std::printf("contact: false touches in 60 s of unloaded noise: %llu\n",
                static_cast<unsigned long long>(d.touches()));
    assert_int_equal(static_cast<int>(d.touches()), 0);
    // and a real 0.1 N*m load is found within the filter delay
    int ticks = 0;
    while (d.update(0.1 + n(rng), 0.3) != Edge::touched) assert_true(++ticks < 20);
}

void bad_input_is_counted(void**) {
    ContactDetector d{ContactConfig{}};
    assert_true(d.update(NAN, 0.1) == Edge::none);
    assert_true(d.update(0.1, INFINITY) == Edge::none);
    assert_int_equal(static_cast<int>(d.bad_input()), 2);
    assert_true(d.filtered_torque() == 0.0);
}

using B3 = std::array<bool, kFingers>;

void check(const Coordination& c, B3 may, bool all) {
    for (int i = 0; i < kFingers; ++i)
        if (c.may_close[static_cast<std::size_t>(i)] != may[static_cast<std::size_t>(i)])
            fail_msg("finger %d may_close %d, expected %d", i + 1, c.may_close[static_cast<std::size_t>(i)],
                     may[static_cast<std::size_t>(i)]);
    assert_true(c.all_touching == all);
}

void one_finger(void**) {
    check(coordinate({true, false, false}, {false, false, false}), {true, false, false}, false);
    // the only selected finger touching is "all": the grasp goes on at once
    check(coordinate({true, false, false}, {true, false, false}), {true, false, false}, true);
    // a touching finger that is not selected holds nobody back
    check(coordinate({true, false, false}, {false, true, true}), {true, false, false}, false);
}

void two_fingers_either_order(void**) {
    const B3 sel{true, true, false};
    check(coordinate(sel, {true, false, false}), {false, true, false}, false);  // F1 first: F1 waits
    check(coordinate(sel, {false, true, false}), {true, false, false}, false);  // F2 first: F2 waits
    check(coordinate(sel, {true, true, false}), {true, true, false}, true);     // both: grasp
}

void three_fingers_every_order(void**) {
    const B3 sel{true, true, true};
    const int orders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (const auto& o : orders) {
        B3 touch{false, false, false};
        check(coordinate(sel, touch), {true, true, true}, false);
        for (int step = 0; step < 3; ++step) {
            touch[static_cast<std::size_t>(o[step])] = true;
            const Coordination c = coordinate(sel, touch);
            if (step < 2) {
                B3 may{};
                for (int i = 0; i < 3; ++i) may[static_cast<std::size_t>(i)] = !touch[static_cast<std::size_t>(i)];
                check(c, may, false);  // the touching ones wait, the others close
            } else {
                check(c, {true, true, true}, true);  // all touched: the grasp goes on
            }
        }
        // one slips off during the grasp: the other two wait for it again
        touch[static_cast<std::size_t>(o[0])] = false;
        B3 may{true, true, true};
        may[static_cast<std::size_t>(o[1])] = false;
        may[static_cast<std::size_t>(o[2])] = false;
        check(coordinate(sel, touch), may, false);
    }
}

void nothing_selected(void**) {
    const Coordination c = coordinate({false, false, false}, {true, true, true});
    check(c, {false, false, false}, false);
    assert_false(c.any_touching);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(hysteresis),
        cmocka_unit_test(contact_angle_is_last_quiet_angle),
        cmocka_unit_test(noise_alone_is_not_contact),
        cmocka_unit_test(bad_input_is_counted),
        cmocka_unit_test(one_finger),
        cmocka_unit_test(two_fingers_either_order),
        cmocka_unit_test(three_fingers_every_order),
        cmocka_unit_test(nothing_selected),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
