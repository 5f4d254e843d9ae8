// The hand's CAN budget (docs/can-schedule.md) with the tick split as the slave box runs it: the
// lockstep rig's slave, hand-io's request at its release and its set-points at its second release
// (app::setpoint_offset later), the pucks replying after their latency, the frames arbitrated by id
// as they queue. Measured on what the emulated bus carried (can::WireLog), not on the driver.
#include <string>

#include "drivers/can/wire_log.hpp"
#include "drivers/hand_emu/bus_budget.hpp"
#include "rt/world/lockstep_rig.hpp"
#include "tests/support/objects_file.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;

namespace {

void split_tick_budget_at_the_deployed_offset(void**) {
    world::LockstepRig rig;
    world::RigSpec rs;
    rs.objects_file = test::objects_file();
    std::string err;
    if (!rig.build(rs, &err)) fail_msg("%s", err.c_str());
    const rt::StepLoop io = rig.slave().loops().at(0);  // hand-io: its period and set-point release
    assert_non_null(io.config.after);
    const rt::Nanos period = io.config.period, offset = io.config.after_offset;
    rt::LockstepRunner runner(42);
    rig.add_loops(runner);
    runner.run_for(100 * rt::kMillisecond);
    can::WireLog log(16 * 1024);
    rig.slave_world().hand().tap(&log);
    runner.run_for(1001 * period);  // 1000 whole ticks and the request of the next
    rig.slave_world().hand().tap(nullptr);
    const hand_emu::BusBudget b = hand_emu::measure_bus_budget(log, period);
    print_message("offset %lld us: worst 1 ms window %.1f %%, GET P tick ends %lld us, GET SG tick %lld us, "
                  "SET P waited <= %lld us, ages <= %lld / %lld us, SET P >= %.0f Hz\n",
                  static_cast<long long>(offset / 1000), b.worst_window_pct,
                  static_cast<long long>(b.position_tick_end / 1000), static_cast<long long>(b.strain_tick_end / 1000),
                  static_cast<long long>(b.setpoint_wait_max / 1000), static_cast<long long>(b.position_age_max / 1000),
                  static_cast<long long>(b.strain_age_max / 1000), b.setpoint_hz_min);
    assert_int_equal(log.lost(), 0);
    assert_int_equal(b.ticks, 1000);
    // the bus saw the set-points when hand-io's second release sent them
    assert_int_equal(b.setpoint_sent_min, offset);
    assert_int_equal(b.setpoint_sent_max, offset);
    // the budget (issue 3)
    assert_true(b.worst_window_pct <= 70.0);
    assert_true(b.worst_window_pct > 60.0);  // the schedule really is on the wire
    assert_int_equal(b.ticks_over_period, 0);
    assert_true(b.position_tick_end <= period);
    assert_true(b.strain_tick_end <= period);
    assert_true(b.position_age_max <= 2 * rt::kMillisecond);
    assert_true(b.strain_age_max <= 2 * rt::kMillisecond);
    assert_true(b.setpoint_hz_min >= 500.0);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(split_tick_budget_at_the_deployed_offset),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
