// The real-time runner on real threads: grid releases, the skip-ahead overrun policy checked
// against the release times the step itself saw, execution-time statistics, several loops at
// their own rates, stop(), and the supervisor tripping on a loop that always overruns.
// No assertion depends on how fast this machine is: slow steps spin until a chosen point in time.
#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <thread>
#include <vector>

#include "rt/clocks.hpp"
#include "rt/periodic_runner.hpp"
#include "rt/rate_supervisor.hpp"

#include "tests/support/cmocka.hpp"  // last: cmocka.h defines macros such as fail()

using namespace teleop::rt;

namespace {

RtPlan best_effort_plan() {
    return plan_realtime(probe_environment(), RtRequest{}, RtPolicy::kBestEffort);
}

void spin_until(Nanos t) {
    while (monotonic_now() < t) {
    }
}

// Records the `now` of every tick (storage reserved up front); on chosen ticks it runs for
// `slow_for` (> one period), so the tick must overrun: it ends at least slow_for after its release.
class SlowStep final : public Step {
public:
    SlowStep(std::size_t capacity, Nanos slow_for) : slow_for_(slow_for) { nows.resize(capacity); }
    void step(Nanos now) noexcept override {
        if (n == 0) {  // test probes of the thread the runner set up
            sched_param sp{};
            pthread_getschedparam(pthread_self(), &policy, &sp);
            priority = sp.sched_priority;
        }
        if (sched_getcpu() != first_cpu && n > 0) cpu_changes++;
        if (n == 0) first_cpu = sched_getcpu();
        if (n < nows.size()) nows[n] = now;
        if (slow_every != 0 && n % slow_every == slow_phase) spin_until(monotonic_now() + slow_for_);
        ++n;
    }
    std::vector<Nanos> nows;
    std::size_t n = 0;
    std::size_t slow_every = 0, slow_phase = 0;
    int policy = -1, priority = -1, first_cpu = -1, cpu_changes = 0;

private:
    Nanos slow_for_;
};

LoopConfig loop(const char* name, Nanos period, int priority, std::uint64_t max_ticks) {
    LoopConfig c;
    c.name = name;
    c.period = period;
    c.priority = priority;
    c.max_ticks = max_ticks;
    return c;
}

// Two loops on one runner, run until both reached their tick counts.
void run_both(PeriodicRunner& runner, SlowStep& a, const LoopConfig& ca, SlowStep& b, const LoopConfig& cb) {
    runner.add(a, ca);
    runner.add(b, cb);
    assert_string_equal(runner.start().c_str(), "");
    runner.join();
}

}  // namespace

static void releases_stay_on_the_grid_and_overruns_skip_ahead(void**) {
    const Nanos period = 2 * kMillisecond;
    SlowStep step(60, period * 5 / 2);  // every 10th tick runs 2.5 periods past its release
    step.slow_every = 10;
    step.slow_phase = 3;
    PeriodicRunner runner(best_effort_plan());
    runner.add(step, loop("slow", period, 80, 60));
    assert_string_equal(runner.start().c_str(), "");
    runner.join();
    assert_true(runner.finished());
    const LoopCounters& k = runner.counters(0);
    assert_int_equal(k.ticks.load(), 60);
    assert_int_equal(step.n, 60);
    // Every release is on the grid; the gaps the step saw are exactly the skipped releases.
    std::uint64_t skipped_seen = 0;
    for (std::size_t i = 1; i < 60; ++i) {
        const Nanos gap = step.nows[i] - step.nows[i - 1];
        assert_int_equal(gap % period, 0);
        assert_true(gap >= period);
        skipped_seen += static_cast<std::uint64_t>(gap / period - 1);
        if (i % 10 == 4) assert_true(gap >= 3 * period);  // after a slow tick: never caught up
    }
    assert_int_equal(k.missed_releases.load(), skipped_seen);
    assert_true(k.overruns.load() >= 6);           // the six slow ticks, plus any the machine added
    assert_true(k.missed_releases.load() >= 12);   // each slow tick passes at least two releases
    const Histogram& exec = runner.exec_time(0);
    assert_int_equal(exec.count(), 60);
    assert_true(exec.max() >= period * 5 / 2);
    assert_true(exec.min() <= exec.mean() && exec.mean() <= static_cast<double>(exec.max()));
    assert_true(exec.quantile(0.99) <= exec.max());
    assert_int_equal(runner.latency(0).count(), 60);
}

static void several_loops_at_their_own_rates(void**) {
    SlowStep fast(200, 0), slow(200, 0);
    PeriodicRunner runner(best_effort_plan());
    LoopConfig b = loop("slow", 5 * kMillisecond, 70, 40);
    b.cpu = 0;
    run_both(runner, fast, loop("fast", kMillisecond, 80, 200), slow, b);
    assert_int_equal(runner.counters(0).ticks.load(), 200);
    assert_int_equal(runner.counters(1).ticks.load(), 40);
    assert_int_equal(fast.nows[0], slow.nows[0]);  // one common start, phase 0
    for (std::size_t i = 1; i < 40; ++i) assert_int_equal((slow.nows[i] - slow.nows[0]) % (5 * kMillisecond), 0);
    assert_true(runner.tid(0) > 0 && runner.tid(1) > 0 && runner.tid(0) != runner.tid(1));
    // each thread got its own policy and priority, and the pinned one stayed on CPU 0
    const bool fifo = best_effort_plan().fifo;
    assert_int_equal(fast.policy, fifo ? SCHED_FIFO : SCHED_OTHER);
    assert_int_equal(fast.priority, fifo ? 80 : 0);
    assert_int_equal(slow.priority, fifo ? 70 : 0);
    assert_int_equal(runner.priority(1), fifo ? 70 : 0);
    assert_int_equal(slow.first_cpu, 0);
    assert_int_equal(slow.cpu_changes, 0);
}

// Priority 0 is SCHED_OTHER even when the plan has SCHED_FIFO: how teleopd runs its chores loop
// (rt.telemetry) beside the FIFO loops.
static void a_priority_0_loop_runs_sched_other_beside_fifo_loops(void**) {
    SlowStep fifo_step(20, 0), other_step(20, 0);
    PeriodicRunner runner(best_effort_plan());
    run_both(runner, fifo_step, loop("fifo", kMillisecond, 80, 20), other_step, loop("chores", 10 * kMillisecond, 0, 5));
    assert_int_equal(runner.counters(1).ticks.load(), 5);
    assert_int_equal(other_step.policy, SCHED_OTHER);
    assert_int_equal(other_step.priority, 0);
    assert_int_equal(runner.priority(1), 0);
    assert_int_equal(fifo_step.policy, best_effort_plan().fifo ? SCHED_FIFO : SCHED_OTHER);
}

static void stop_ends_an_endless_loop(void**) {
    SlowStep step(16, 0);
    PeriodicRunner runner(best_effort_plan());
    LoopConfig c;
    c.period = kMillisecond;
    runner.add(step, c);
    assert_string_equal(runner.start().c_str(), "");
    while (runner.counters(0).ticks.load() < 5) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    runner.stop();
    runner.join();
    assert_true(runner.finished());
    assert_true(runner.counters(0).ticks.load() >= 5);
}

static void bad_loop_configs_are_refused_with_a_reason(void**) {
    SlowStep step(1, 0);
    {
        PeriodicRunner runner(best_effort_plan());
        LoopConfig c;
        c.name = "nowhere";
        c.cpu = 4096;
        runner.add(step, c);
        const std::string e = runner.start();
        assert_true(e.find("loop 'nowhere': CPU 4096 does not exist") != std::string::npos);
    }
    {
        PeriodicRunner runner(best_effort_plan());
        LoopConfig c;
        c.name = "zero";
        c.period = 0;
        runner.add(step, c);
        assert_true(runner.start().find("period must be positive") != std::string::npos);
    }
    {
        PeriodicRunner runner(best_effort_plan());
        SlowStep second(1, 0);
        LoopConfig c;
        c.name = "late";
        c.after = &second;
        c.after_offset = c.period;  // would run into the next release
        runner.add(step, c);
        assert_true(runner.start().find("loop 'late': after_offset 1000000 ns is outside the period") != std::string::npos);
    }
}

namespace {
struct Recorder final : TripHandler {
    void on_trip(const Trip& t) noexcept override {
        reason.store(static_cast<int>(t.reason));
        calls.fetch_add(1);
    }
    std::atomic<int> calls{0};
    std::atomic<int> reason{-1};
};
}  // namespace

static void supervisor_trips_a_loop_that_keeps_overrunning(void**) {
    const Nanos period = kMillisecond;
    SlowStep step(64, period * 3 / 2);  // every tick overruns
    step.slow_every = 1;
    Recorder rec;
    SupervisorConfig sc;
    sc.trip_after_misses = 10;
    RateSupervisor sup(sc, rec);
    PeriodicRunner runner(best_effort_plan());
    const LoopConfig c = loop("overrunning", period, 80, 30);
    const LoopConfig s = loop("supervisor", 10 * kMillisecond, 0, 20);
    const std::size_t loop = runner.add(step, c);
    sup.watch("overrunning", runner.counters(loop), period);
    runner.add(sup, s);
    assert_string_equal(runner.start().c_str(), "");
    runner.join();
    assert_int_equal(runner.counters(loop).overruns.load(), 30);
    assert_int_equal(runner.counters(loop).longest_miss_streak.load(), 30);
    assert_int_equal(rec.calls.load(), 1);
    assert_int_equal(rec.reason.load(), static_cast<int>(TripReason::kDeadlineMisses));
}

// LoopConfig::after: the second release runs on the loop's own thread (the device it drives is
// not shared between threads), at release + offset, once per tick.
static void a_second_release_runs_on_the_loops_thread_at_its_offset(void**) {
    struct ThreadStep final : Step {
        void step(Nanos now) noexcept override {
            if (n < nows.size()) nows[n] = now;
            if (n == 0) thread = pthread_self();
            else if (!pthread_equal(thread, pthread_self())) thread_changes++;
            ++n;
        }
        std::vector<Nanos> nows = std::vector<Nanos>(20);
        std::size_t n = 0;
        pthread_t thread{};
        int thread_changes = 0;
    } first, second;
    PeriodicRunner runner(best_effort_plan());
    LoopConfig c = loop("io", kMillisecond, 80, 20);
    c.after = &second;
    c.after_offset = 200 * kMicrosecond;
    runner.add(first, c);
    assert_string_equal(runner.start().c_str(), "");
    runner.join();
    assert_int_equal(first.n, 20);
    assert_int_equal(second.n, 20);
    for (std::size_t i = 0; i < 20; ++i) assert_int_equal(second.nows[i], first.nows[i] + c.after_offset);
    assert_true(pthread_equal(first.thread, second.thread));
    assert_int_equal(first.thread_changes + second.thread_changes, 0);
    assert_int_equal(runner.counters(0).ticks.load(), 20);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(releases_stay_on_the_grid_and_overruns_skip_ahead),
        cmocka_unit_test(several_loops_at_their_own_rates),
        cmocka_unit_test(a_second_release_runs_on_the_loops_thread_at_its_offset),
        cmocka_unit_test(a_priority_0_loop_runs_sched_other_beside_fifo_loops),
        cmocka_unit_test(stop_ends_an_endless_loop),
        cmocka_unit_test(bad_loop_configs_are_refused_with_a_reason),
        cmocka_unit_test(supervisor_trips_a_loop_that_keeps_overrunning),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
