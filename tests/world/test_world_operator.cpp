// The scripted operator's trial bookkeeping (rt/world/demo_operator.cpp): a trial that times out
// costs that trial only. Before the fix, the next trial's timeout clock still ran from the timed-out
// trial's start, so when the hand did not open at once every later trial of the run was recorded
// as timed out on consecutive ticks (the lockstep soak's cascades, docs/faults.md "Soak").
#include "rt/world/demo_operator.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop;

static void a_timed_out_trial_does_not_time_out_the_next(void**) {
    world::DemoOperatorConfig cfg;
    cfg.trials = 3;
    cfg.timeout_s = 1.0;
    world::DemoOperator op(cfg);
    // a rig that answers nothing: homed and ready, but no finger is ever selected, and the hand
    // stays closed (1 rad), so the operator can neither start a trial's gestures nor open the hand
    app::MasterView v;
    v.homed = v.ready = v.link_up = v.grip_valid = true;
    v.slave_angle = {1.0, 1.0, 1.0, 0.0};
    world::GripFeel g;
    int first_timeout_tick = -1, second_timeout_tick = -1;
    for (int tick = 0; tick < 10'000 && second_timeout_tick < 0; ++tick) {
        v.t += rt::kMillisecond;
        op.tick(v, g);
        if (first_timeout_tick < 0 && op.trials_done() == 1) first_timeout_tick = tick;
        if (second_timeout_tick < 0 && op.trials_done() == 2) second_timeout_tick = tick;
    }
    print_message("trial 0 timed out at tick %d, trial 1 at tick %d\n", first_timeout_tick, second_timeout_tick);
    assert_true(first_timeout_tick > 0);
    assert_true(op.result(0).timed_out);
    // the next trial gets its own timeout_s (1000 ticks), not the next tick
    assert_true(second_timeout_tick >= first_timeout_tick + 1000);
    assert_true(op.result(1).timed_out);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_timed_out_trial_does_not_time_out_the_next),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
