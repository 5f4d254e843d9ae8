// The lockstep runner: exact multi-rate release times in virtual time, priority order for ties,
// seeded tie order for equal priorities, and replay: same seed, same sequence.
#include <cstdint>
#include <vector>

#include "rt/lockstep_runner.hpp"

#include "tests/support/cmocka.hpp"  // last: cmocka.h defines macros such as fail()

using namespace teleop::rt;

namespace {

struct Call {
    int loop;
    Nanos now;
    bool operator==(const Call&) const = default;
};

// Records every call into a shared trace; also checks the virtual clock agrees with `now`.
class TraceStep final : public Step {
public:
    TraceStep(int id, std::vector<Call>& trace, const Clock& clock) : id_(id), trace_(trace), clock_(clock) {}
    void step(Nanos now) noexcept override {
        if (clock_.now() != now) clock_mismatches++;
        trace_.push_back({id_, now});
    }
    int clock_mismatches = 0;

private:
    int id_;
    std::vector<Call>& trace_;
    const Clock& clock_;
};

std::vector<Call> run_three_equal(std::uint64_t seed) {
    std::vector<Call> trace;
    trace.reserve(4000);
    LockstepRunner r(seed);
    TraceStep a(0, trace, r.clock()), b(1, trace, r.clock()), c(2, trace, r.clock());
    r.add(a, kMillisecond);
    r.add(b, kMillisecond);
    r.add(c, kMillisecond);
    r.run_for(kSecond);
    return trace;
}

}  // namespace

static void multi_rate_releases_are_exact(void**) {
    std::vector<Call> trace;
    trace.reserve(2000);
    LockstepRunner r(1);
    TraceStep fast(0, trace, r.clock()), slow(1, trace, r.clock()), odd(2, trace, r.clock());
    r.add(fast, kMillisecond);                                  // 1 kHz
    r.add(slow, 10 * kMillisecond);                             // 100 Hz estimator
    r.add(odd, 3 * kMillisecond, 500 * kMicrosecond);           // 333 Hz, offset 0.5 ms
    r.run_for(kSecond);
    assert_int_equal(r.counters(0).ticks.load(), 1000);
    assert_int_equal(r.counters(1).ticks.load(), 100);
    assert_int_equal(r.counters(2).ticks.load(), 334);  // 0.5, 3.5, ... 999.5 ms
    assert_int_equal(r.clock().now(), kSecond);
    Nanos last[3] = {-kMillisecond, -10 * kMillisecond, 500 * kMicrosecond - 3 * kMillisecond};
    const Nanos period[3] = {kMillisecond, 10 * kMillisecond, 3 * kMillisecond};
    Nanos prev = 0;
    for (const Call& c : trace) {
        assert_true(c.now >= prev);  // merged in time order
        prev = c.now;
        assert_int_equal(c.now - last[c.loop], period[c.loop]);
        last[c.loop] = c.now;
    }
    assert_int_equal(fast.clock_mismatches + slow.clock_mismatches + odd.clock_mismatches, 0);
    // half-open: continuing runs the release at exactly 1 s next, once
    r.run_for(kMillisecond);
    assert_int_equal(r.counters(0).ticks.load(), 1001);
    assert_int_equal(trace.back().now, kSecond);
}

static void higher_priority_runs_first_at_the_same_instant(void**) {
    for (std::uint64_t seed : {1u, 2u, 3u, 99u}) {
        std::vector<Call> trace;
        LockstepRunner r(seed);
        TraceStep io(0, trace, r.clock()), link(1, trace, r.clock()), est(2, trace, r.clock());
        r.add(est, 10 * kMillisecond, 0, 40);
        r.add(io, kMillisecond, 0, 90);
        r.add(link, kMillisecond, 0, 80);
        r.run_for(10 * kMillisecond + 1);
        // at t = 0 and t = 10 ms all three are due: io, link, estimator
        assert_int_equal(trace[0].loop, 0);
        assert_int_equal(trace[1].loop, 1);
        assert_int_equal(trace[2].loop, 2);
        const std::size_t n = trace.size();
        assert_int_equal(trace[n - 3].loop, 0);
        assert_int_equal(trace[n - 1].loop, 2);
        assert_int_equal(trace[n - 1].now, 10 * kMillisecond);
    }
}

static void same_seed_replays_exactly(void**) {
    const auto first = run_three_equal(42);
    const auto second = run_three_equal(42);
    assert_int_equal(first.size(), 3000);
    assert_true(first == second);
}

static void different_seeds_order_ties_differently(void**) {
    const auto a = run_three_equal(42);
    const auto b = run_three_equal(43);
    assert_int_equal(a.size(), b.size());
    assert_false(a == b);
    // but only the order within an instant differs: the multiset of calls per instant is the same
    for (std::size_t i = 0; i < a.size(); ++i) assert_int_equal(a[i].now, b[i].now);
    // and every permutation of the three appears over 1000 instants (the shuffle is not stuck)
    int seen[6] = {};
    for (std::size_t i = 0; i < a.size(); i += 3) {
        const int key = a[i].loop * 3 + a[i + 1].loop;  // first two fix the permutation
        const int index[] = {-1, 0, 1, 2, -1, 3, 4, 5, -1};
        seen[index[key]]++;
    }
    for (int s : seen) assert_true(s > 50);
}

static void loops_start_at_runner_start_plus_phase(void**) {
    std::vector<Call> trace;
    LockstepRunner r(7, 5 * kSecond);
    TraceStep s(0, trace, r.clock());
    r.add(s, 2 * kMillisecond, kMillisecond);
    r.run_until(5 * kSecond + 6 * kMillisecond);
    assert_int_equal(trace.size(), 3);
    assert_int_equal(trace[0].now, 5 * kSecond + kMillisecond);
    assert_int_equal(trace[2].now, 5 * kSecond + 5 * kMillisecond);
    // time never runs backwards
    r.run_until(kSecond);
    assert_int_equal(r.clock().now(), 5 * kSecond + 6 * kMillisecond);
}

// A freeze (SIGSTOP, then SIGCONT): nothing runs while frozen; each loop then wakes once, late, with
// its overdue release as `now`, and skips ahead as PeriodicRunner does: one overrun, the passed
// releases counted as missed, the wake-up gap recorded.
static void a_freeze_wakes_each_loop_once_late_then_skips_ahead(void**) {
    std::vector<Call> trace;
    LockstepRunner r(3);
    TraceStep s(0, trace, r.clock());
    const std::size_t i = r.add(s, kMillisecond);
    r.run_for(10 * kMillisecond);  // releases 0..9 ms
    r.freeze(2500 * kMicrosecond);  // frozen from 10 ms to 12.5 ms
    r.run_until(15 * kMillisecond);
    // 10 ms runs late at 12.5 ms; 11 and 12 ms are skipped; 13 and 14 ms on time
    assert_int_equal(trace.size(), 13);
    assert_int_equal(trace[10].now, 10 * kMillisecond);
    assert_int_equal(trace[11].now, 13 * kMillisecond);
    assert_int_equal(trace[12].now, 14 * kMillisecond);
    assert_int_equal(s.clock_mismatches, 1);  // only the late tick: woken at 12.5 ms for 10 ms
    const LoopCounters& c = r.counters(i);
    assert_int_equal(c.ticks.load(), 13);
    assert_int_equal(c.overruns.load(), 1);
    assert_int_equal(c.missed_releases.load(), 2);
    assert_int_equal(c.max_latency.load(), 2500 * kMicrosecond);
    assert_int_equal(c.longest_gap.load(), 3500 * kMicrosecond);  // woke at 9 ms, then at 12.5 ms
}

// LoopConfig::after: the loop's second release runs at release + offset, after every loop due at
// the release itself (a device loop's set-points after the control loop of the same tick), once
// per release; it is not a loop of its own.
static void a_second_release_follows_the_tick_it_belongs_to(void**) {
    std::vector<Call> trace;
    trace.reserve(16);
    LockstepRunner r(3);
    TraceStep io(0, trace, r.clock()), control(1, trace, r.clock()), setpoints(2, trace, r.clock());
    const Nanos off = 200 * kMicrosecond;
    r.add(io, kMillisecond, 0, 90, "io", &setpoints, off);
    r.add(control, kMillisecond, 0, 80, "control");
    r.run_for(3 * kMillisecond);
    std::vector<Call> want;
    for (Nanos t = 0; t < 3 * kMillisecond; t += kMillisecond) {
        want.push_back({0, t});
        want.push_back({1, t});
        want.push_back({2, t + off});
    }
    assert_true(trace == want);
    assert_int_equal(r.size(), 2);
    assert_int_equal(r.counters(0).ticks.load(), 3);
    assert_int_equal(setpoints.clock_mismatches, 0);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(multi_rate_releases_are_exact),
        cmocka_unit_test(a_second_release_follows_the_tick_it_belongs_to),
        cmocka_unit_test(higher_priority_runs_first_at_the_same_instant),
        cmocka_unit_test(same_seed_replays_exactly),
        cmocka_unit_test(different_seeds_order_ties_differently),
        cmocka_unit_test(loops_start_at_runner_start_plus_phase),
        cmocka_unit_test(a_freeze_wakes_each_loop_once_late_then_skips_ahead),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
