// Both applications on the real-time runner, every loop its own thread, in one process over UDP on
// loopback: the rings and atomics between the loops under real concurrency (this suite also runs
// under TSan), a live session, the scripted operator's homing and a pre-contact started, no
// allocation-related faults, and a clean stop.
#include <atomic>
#include <cstdio>
#include <functional>
#include <memory>

#include "rt/world/master_world.hpp"
#include "rt/world/slave_world.hpp"
#include "rt/config/config.hpp"
#include "rt/clocks.hpp"
#include "rt/periodic_runner.hpp"
#include "rt/process.hpp"
#include "tests/system/sys_files.hpp"
#include "tests/support/ports.hpp"
#include "tests/support/wait.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop;

namespace {

// Runs a loop's step, then asks `seen` about state that loop's own thread owns (so the question
// is not a data race) and publishes the answer for the test's thread to poll.
struct Watch final : rt::Step {
    Watch(const char* loop, std::function<bool()> q) : name(loop), seen(std::move(q)) {}
    void step(rt::Nanos now) noexcept override {
        inner->step(now);
        if (!done.load(std::memory_order_relaxed) && seen()) done.store(true, std::memory_order_release);
    }
    const char* name;    // the loop it watches
    rt::Step* inner = nullptr;
    std::function<bool()> seen;
    std::atomic<bool> done{false};
};

}  // namespace

static void both_boxes_threaded(void**) {
    sys_test::Scratch s;
    config::TeleopConfig mc, sc;
    std::string err;
    const std::string tag = std::to_string(getpid());
    const std::vector<std::uint16_t> port = test::free_udp_ports(2);
    if (port.empty()) fail_msg("no free UDP ports");
    assert_true(config::parse_config(sys_test::box_config("master", "127.0.0.1", port[0], "127.0.0.1", port[1], "thr-m-" + tag,
                                                          "operator = \"exp2\"\ntrials = 1"),
                                     s.dir + "/master.toml", &mc, &err));
    assert_true(config::parse_config(sys_test::box_config("slave", "127.0.0.1", port[1], "127.0.0.1", port[0], "thr-s-" + tag,
                                                          "objects = [\"tennis-ball\"]"),
                                     s.dir + "/slave.toml", &sc, &err));
    // each box's emulated world first, the product on its devices
    auto master_world = world::MasterWorld::create(mc, {}, &err);
    auto slave_world = world::SlaveWorld::create(sc, &err);
    if (!master_world || !slave_world) fail_msg("%s", err.c_str());
    auto master = app::MasterApp::create(mc, master_world->options(), &err);
    auto slave = app::SlaveApp::create(sc, slave_world->options(), &err);
    if (!master || !slave) fail_msg("%s", err.c_str());
    master_world->attach(*master);
    slave_world->attach(*slave);
    assert_string_equal(slave->start().c_str(), "");
    assert_string_equal(master->start().c_str(), "");

    rt::RtRequest req;
    req.priority = 60;
    req.lock_memory = false;
    const rt::RtPlan plan = rt::plan_realtime(rt::probe_environment(), req, rt::RtPolicy::kBestEffort);
    rt::PeriodicRunner runner(plan);
    // done when the master has started a pre-contact and the slave has run a trial, each asked in
    // its control loop's thread (homing takes ~1.7 s; the bound is for a broken run)
    Watch master_started("master-link", [&] { return master->control().counters().precontacts >= 1; });
    Watch slave_ran("slave-link", [&] { return slave->control().counters().precontacts >= 1; });
    auto add = [&](const std::vector<rt::StepLoop>& loops) {
        for (const rt::StepLoop& l : loops) {
            rt::Step* step = l.step;
            for (Watch* w : {&master_started, &slave_ran})
                if (l.config.name == w->name) {
                    w->inner = l.step;
                    step = w;
                }
            runner.add(*step, l.config);
        }
    };
    add(slave_world->loops(slave->loops()));
    add(master_world->loops(master->loops()));
    assert_string_equal(runner.start().c_str(), "");
    const bool done = test::wait_until(
        [&] { return master_started.done.load(std::memory_order_acquire) && slave_ran.done.load(std::memory_order_acquire); },
        120.0);
    master->control().trip();
    slave->control().trip();
    // let every loop run 50 ticks after the trip (the old code slept 50 ms here)
    std::vector<std::uint64_t> at_trip;
    for (std::size_t i = 0; i < runner.size(); ++i) at_trip.push_back(runner.counters(i).ticks.load());
    test::wait_until(
        [&] {
            for (std::size_t i = 0; i < runner.size(); ++i)
                if (runner.counters(i).ticks.load() < at_trip[i] + 50) return false;
            return true;
        },
        30.0);
    runner.stop();
    runner.join();
    // read after join: the loops' threads are gone
    const app::MasterView& m = master->control().view();
    std::printf("%s: operator %s, link epoch %llu/%llu, homed %d, precontacts %llu, slave pre-contacts %llu\n",
                done ? "done" : "not done in 120 s", master_world->demo()->phase_name(), static_cast<unsigned long long>(master->link().epoch()),
                static_cast<unsigned long long>(slave->link().epoch()), m.homed,
                static_cast<unsigned long long>(master->control().counters().precontacts),
                static_cast<unsigned long long>(slave->control().counters().precontacts));
    for (std::size_t i = 0; i < runner.size(); ++i)
        std::printf("  %-12s %llu ticks, %llu overruns\n", runner.config(i).name.c_str(),
                    static_cast<unsigned long long>(runner.counters(i).ticks.load()),
                    static_cast<unsigned long long>(runner.counters(i).overruns.load()));
    // The loops' hand-offs in real time (printed, not asserted: on a shared machine a late wake-up
    // is the host's; test_sys_period asserts them in lockstep, where they are exact)
    const app::HandIoCounters& io = slave->hand_io().counters();
    std::printf("hand-offs: master-link %llu of %llu ticks without a new grip sample; slave-link %llu of %llu without a "
                "new hand sample; hand-io %llu of %llu set-point releases without a new set-point\n",
                static_cast<unsigned long long>(master->control().counters().stale_grip),
                static_cast<unsigned long long>(master->control().counters().ticks),
                static_cast<unsigned long long>(slave->control().counters().stale_hand),
                static_cast<unsigned long long>(slave->control().counters().ticks),
                static_cast<unsigned long long>(io.setpoint_releases - io.setpoints),
                static_cast<unsigned long long>(io.setpoint_releases));
    assert_true(master->link().epoch() >= 1 && slave->link().epoch() >= 1);
    assert_true(m.homed);
    assert_true(master->control().counters().precontacts >= 1);
    assert_true(slave->control().counters().precontacts >= 1);
    // The safe shutdown runs on a runner of its own: 50 hold and 10 idle hand ticks, each with its set-point.
    const app::HandIoCounters before = slave->hand_io().counters();
    slave->shutdown(plan);
    assert_int_equal(slave->hand_io().counters().ticks - before.ticks, 60);
    assert_int_equal(slave->hand_io().counters().setpoints - before.setpoints, 60);
    master->shutdown();
}

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(both_boxes_threaded)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
