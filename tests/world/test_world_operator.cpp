// The scripted operator (rt/world/demo_operator.hpp) against a master view the test writes by hand:
// its trial clock, and what it does after an aborted pre-contact. Found by `make soak`: one trial
// that ran out of time ended every later trial of the round at once, and an operator that started
// a pre-contact again while a finger still pressed never got one.
#include <algorithm>
#include <string>

#include "rt/world/demo_operator.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;
using teleop::control::PreContactState;

namespace {

// A master as the operator sees it: finger selection toggles on each button press, the rest is
// whatever the test sets.
struct FakeMaster {
    world::DemoOperatorConfig cfg;
    app::MasterView v;
    std::uint8_t buttons = 0;
    int precontact_requests = 0;

    FakeMaster() {
        cfg.trials = 3;
        cfg.timeout_s = 2.0;
        v.homed = v.ready = v.link_up = v.grip_valid = true;
        v.selected = {true, true, true};
        v.slave_angle = {cfg.open_angle, cfg.open_angle, cfg.open_angle, 0.0};
    }
    world::OperatorAction tick(world::DemoOperator& op) {
        const world::OperatorAction a = op.tick(v, {});
        for (int f = 0; f < app::kFingers; ++f) {
            const std::uint8_t bit = cfg.button_of[static_cast<std::size_t>(f)];
            if ((a.buttons & bit) && !(buttons & bit)) v.selected[static_cast<std::size_t>(f)] = !v.selected[static_cast<std::size_t>(f)];
        }
        buttons = a.buttons;
        if (a.start_precontact) ++precontact_requests;
        return a;
    }
    void run(world::DemoOperator& op, double s) {
        for (int i = 0; i < static_cast<int>(s / cfg.tick_s); ++i) tick(op);
    }
};

void a_timed_out_trial_does_not_end_the_next(void**) {
    FakeMaster m;  // the master never starts a pre-contact, and the hand never opens
    world::DemoOperator op(m.cfg);
    m.run(op, 2.0 + m.cfg.timeout_s + 1.0);  // homing, trial 0 times out, the hand stays closed
    assert_int_equal(op.trials_done(), 1);
    assert_true(op.result(0).timed_out);
    m.run(op, 5.0);  // still not open: trial 1 has not begun, so it cannot run out of time
    assert_int_equal(op.trials_done(), 1);
    m.v.slave_angle = {0.0, 0.0, 0.0, 0.0};  // the hand opens: trial 1 begins, with its own clock
    m.run(op, 1.0);
    assert_int_equal(op.trials_done(), 1);
    m.run(op, m.cfg.timeout_s);
    assert_int_equal(op.trials_done(), 2);
    assert_true(op.result(1).t_end - op.result(1).t_start >= m.cfg.timeout_s);
}

void an_aborted_precontact_is_tried_again_only_after_letting_go(void**) {
    FakeMaster m;
    m.cfg.timeout_s = 60.0;
    world::DemoOperator op(m.cfg);
    for (int i = 0; i < 10000 && std::string(op.phase_name()) != "start-precontact"; ++i) m.tick(op);
    assert_string_equal(op.phase_name(), "start-precontact");
    m.v.precontact = PreContactState::approach;
    m.run(op, 0.1);
    // the pre-contact aborts with the fingers pressing on the object (3 N felt)
    m.v.precontact = PreContactState::aborted;
    m.v.abort = control::PreContactAbort::contact_lost;
    m.v.contact = {true, true, true};
    m.v.f_m = 3.0;
    const int asked = m.precontact_requests;
    double z_min = 1.0;
    for (int i = 0; i < 20000; ++i) z_min = std::min(z_min, m.tick(op).reference[2]);
    // 20 s of pressing: never a new pre-contact against it; it lifted off as far as the
    // workspace goes and clutched (fingers let go) to go on opening
    assert_int_equal(m.precontact_requests, asked);
    assert_true(z_min <= m.cfg.z_back + 1e-9);
    assert_string_not_equal(op.phase_name(), "start-precontact");
    // nothing touches any more: the operator tries again
    m.v.contact = {false, false, false};
    m.v.f_m = 0.0;
    m.run(op, 5.0);
    assert_true(m.precontact_requests > asked);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_timed_out_trial_does_not_end_the_next),
        cmocka_unit_test(an_aborted_precontact_is_tried_again_only_after_letting_go),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
