// No heap allocation in the 1 kHz path after start-up: the hand driver's step (with the CAN log
// on), the emulated bus and the emulated hand, run by the project's lockstep runner, through
// normal streaming, bad input, a lost puck and bus-off.
#include <string>
#include <unistd.h>

#include "rt/lockstep_runner.hpp"
#include "tests/drivers/barrett/bh_fixture.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/alloc_interpose.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/temp_file.hpp"

using namespace teleop;
using namespace teleop::barrett;
using bh_test::Rig;

namespace {
// Sets targets and injects trouble at fixed ticks; a Step like the application's.
struct Scenario final : rt::Step {
    Rig* r = nullptr;
    can::EmuPort* intruder = nullptr;
    int k = 0;
    void step(rt::Nanos) noexcept override {
        ++k;
        for (int d = 0; d < 4; ++d) r->driver.set_target(d, 0.4 + 0.0002 * (k % 500));
        if (k % 7 == 0) {
            can::Frame f;
            f.id = 0x563;
            f.dlc = 5;  // wrong DLC
            intruder->send(f);
            f.id = 0x666;
            f.dlc = 4;  // unknown node
            intruder->send(f);
        }
        if (k == 1500) {
            can::FaultRule drop;
            drop.kind = can::FaultRule::Kind::kDrop;
            drop.id = 13 << 5;
            drop.mask = 0x3E0;
            r->bus.add_fault(drop);
        }
        if (k == 2500) r->host.set_bus_off();
        if (k == 2600) r->host.restart();
    }
};
}  // namespace

static void hot_path_does_not_allocate(void**) {
    test::TempFile file("test_bh_noalloc");
    assert_true(file.ok());
    const char* path = file.path();
    HandConfig dc;
    dc.can_log_path = path;
    Rig r({}, dc);
    can::EmuPort intruder(r.bus);
    assert_string_equal(r.driver.start().c_str(), "");
    Scenario sc;
    sc.r = &r;
    sc.intruder = &intruder;
    rt::LockstepRunner runner(1, r.bus.now());
    runner.add(sc, rt::kMillisecond, 0, 30, "scenario");
    runner.add(r.bus_step, rt::kMillisecond, 0, 20, "emulated bus");
    runner.add(r.driver, rt::kMillisecond, 0, 10, "hand");
    const char* why = nullptr;
    if (!test::alloc_counter_start(&why)) fail_msg("allocation counter inactive: %s", why);
    const test::AllocCounts before = test::alloc_counts();
    runner.run_for(3000 * rt::kMillisecond);
    const test::AllocCounts after = test::alloc_counts();
    print_message("%s: %llu allocations in 3000 ticks\n", test::alloc_counter_mechanism(),
                  static_cast<unsigned long long>(after.allocations - before.allocations));
    assert_int_equal(after.allocations - before.allocations, 0);
    // the run really went through its cases
    assert_int_equal(r.driver.state(), HandState::kFault);
    assert_int_equal(r.driver.digit(2).fault, DigitFault::kMissedReplies);
    assert_true(r.driver.counters().rx_bad_dlc > 300);
    assert_true(r.driver.counters().rx_unknown_node > 300);
    assert_true(r.driver.counters().ticks >= 2999);
    r.driver.flush_log();
}

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(hot_path_does_not_allocate)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
