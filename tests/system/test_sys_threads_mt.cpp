// Both applications on the real-time runner, every loop its own thread, in one process over UDP on
// loopback: the rings and atomics between the loops under real concurrency (this suite also runs
// under TSan), a live session, the scripted operator's homing and a pre-contact started, no
// allocation-related faults, and a clean stop.
#include <cstdio>
#include <ctime>
#include <memory>

#include "rt/app/master_app.hpp"
#include "rt/app/slave_app.hpp"
#include "rt/config/config.hpp"
#include "rt/clocks.hpp"
#include "rt/periodic_runner.hpp"
#include "rt/process.hpp"
#include "tests/system/sys_files.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop;

static void both_boxes_threaded(void**) {
    sys_test::Scratch s;
    config::TeleopConfig mc, sc;
    std::string err;
    const std::string tag = std::to_string(getpid());
    assert_true(config::parse_config(sys_test::box_config("master", "127.0.0.1", 47920, "127.0.0.1", 47921, "thr-m-" + tag,
                                                          "operator = \"exp2\"\ntrials = 1"),
                                     s.dir + "/master.toml", &mc, &err));
    assert_true(config::parse_config(sys_test::box_config("slave", "127.0.0.1", 47921, "127.0.0.1", 47920, "thr-s-" + tag,
                                                          "objects = [\"tennis-ball\"]"),
                                     s.dir + "/slave.toml", &sc, &err));
    auto master = app::MasterApp::create(mc, {}, &err);
    auto slave = app::SlaveApp::create(sc, {}, &err);
    if (!master || !slave) fail_msg("%s", err.c_str());
    assert_string_equal(slave->start().c_str(), "");
    assert_string_equal(master->start().c_str(), "");

    rt::RtRequest req;
    req.priority = 60;
    req.lock_memory = false;
    const rt::RtPlan plan = rt::plan_realtime(rt::probe_environment(), req, rt::RtPolicy::kBestEffort);
    rt::PeriodicRunner runner(plan);
    auto add = [&](const std::vector<app::LoopSpec>& loops) {
        for (const app::LoopSpec& l : loops) {
            rt::LoopConfig lc;
            lc.name = l.name;
            lc.period = l.period;
            lc.priority = l.priority;
            runner.add(*l.step, lc);
        }
    };
    add(slave->loops());
    add(master->loops());
    assert_string_equal(runner.start().c_str(), "");
    const timespec second{1, 0};
    for (int i = 0; i < 6; ++i) nanosleep(&second, nullptr);  // homing ~1.7 s, then select and pre-contact
    master->control().trip();
    slave->control().trip();
    const timespec settle{0, 50'000'000};
    nanosleep(&settle, nullptr);
    runner.stop();
    runner.join();
    // read after join: the loops' threads are gone
    const app::MasterView& m = master->control().view();
    std::printf("after 6 s: operator %s, link epoch %llu/%llu, homed %d, precontacts %llu, slave trials %llu\n",
                master->demo()->phase_name(), static_cast<unsigned long long>(master->link().epoch()),
                static_cast<unsigned long long>(slave->link().epoch()), m.homed,
                static_cast<unsigned long long>(master->control().counters().precontacts),
                static_cast<unsigned long long>(slave->control().counters().trials));
    for (std::size_t i = 0; i < runner.size(); ++i)
        std::printf("  %-12s %llu ticks, %llu overruns\n", runner.config(i).name.c_str(),
                    static_cast<unsigned long long>(runner.counters(i).ticks.load()),
                    static_cast<unsigned long long>(runner.counters(i).overruns.load()));
    assert_true(master->link().epoch() >= 1 && slave->link().epoch() >= 1);
    assert_true(m.homed);
    assert_true(master->control().counters().precontacts >= 1);
    assert_true(slave->control().counters().trials >= 1);
    slave->shutdown(rt::monotonic_now(), true);
    master->shutdown();
}

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(both_boxes_threaded)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
