// The rate supervisor in virtual time: the 997..1003 band at 1 kHz, rate faults, the latched trip
// after N consecutive deadline misses (and not after N-1), the stall trip, and the trip after the
// whole process (supervisor included) was frozen.
#include <cstdint>

#include "rt/lockstep_runner.hpp"
#include "rt/rate_supervisor.hpp"

#include "tests/support/cmocka.hpp"  // last: cmocka.h defines macros such as fail()

using namespace teleop::rt;

namespace {

struct Recorder final : TripHandler {
    void on_trip(const Trip& t) noexcept override {
        ++calls;
        last = t;
    }
    int calls = 0;
    Trip last{};
};

// A fake loop: the test decides per window how many ticks happen and whether they overran.
struct FakeLoop {
    LoopCounters counters;
    Nanos t = 0;  // wake-up times 1 ms apart: no gap ever looks like a stall
    void ticks(int n, bool overran = false) {
        for (int i = 0; i < n; ++i) counters.on_tick(1000, overran, overran ? 1 : 0, t += kMillisecond);
    }
};

// A real step in the lockstep runner whose ticks the supervisor counts.
struct Nop final : Step {
    void step(Nanos) noexcept override {}
};

}  // namespace

static void healthy_1khz_loop_passes_every_window(void**) {
    LockstepRunner r(1);
    Nop loop;
    const std::size_t i = r.add(loop, kMillisecond, 0, 90, "io");
    Recorder rec;
    RateSupervisor sup(SupervisorConfig{}, rec);
    sup.watch("io", r.counters(i), kMillisecond);
    r.add(sup, 10 * kMillisecond, 0, 10, "supervisor");  // 100 Hz, after the io loop at ties
    r.run_for(5 * kSecond + kMillisecond);
    const LoopHealth& h = sup.health(0);
    assert_int_equal(h.expected_per_window, 1000);
    assert_int_equal(h.min_per_window, 997);
    assert_int_equal(h.max_per_window, 1003);
    assert_int_equal(h.windows, 5);
    assert_int_equal(h.last_window_ticks, 1000);
    assert_int_equal(h.rate_faults, 0);
    assert_true(h.rate_ok);
    assert_false(sup.tripped());
    assert_int_equal(rec.calls, 0);
}

static void rate_band_edges(void**) {
    const int counts[] = {996, 997, 1003, 1004};
    const bool ok[] = {false, true, true, false};
    for (int k = 0; k < 4; ++k) {
        FakeLoop loop;
        Recorder rec;
        RateSupervisor sup(SupervisorConfig{}, rec);
        sup.watch("io", loop.counters, kMillisecond);
        sup.step(0);
        loop.ticks(counts[k]);
        sup.step(kSecond);
        assert_int_equal(sup.health(0).windows, 1);
        assert_int_equal(sup.health(0).last_window_ticks, counts[k]);
        assert_int_equal(sup.health(0).rate_ok, ok[k]);
        assert_int_equal(sup.health(0).rate_faults, ok[k] ? 0 : 1);
        assert_false(sup.tripped());  // a rate fault alone is counted, not tripped
    }
}

static void trips_after_n_consecutive_misses_once(void**) {
    FakeLoop loop;
    Recorder rec;
    SupervisorConfig cfg;
    cfg.trip_after_misses = 20;
    RateSupervisor sup(cfg, rec);
    sup.watch("link", loop.counters, kMillisecond);
    sup.step(0);
    // 19 misses, a good tick, 19 misses: repeated but never 20 in a row
    loop.ticks(19, true);
    loop.ticks(1);
    loop.ticks(19, true);
    sup.step(100 * kMillisecond);
    assert_false(sup.tripped());
    assert_int_equal(loop.counters.overruns.load(), 38);
    loop.ticks(1, true);  // 20th consecutive
    sup.step(200 * kMillisecond);
    assert_true(sup.tripped());
    assert_int_equal(rec.calls, 1);
    assert_int_equal(static_cast<int>(rec.last.reason), static_cast<int>(TripReason::kDeadlineMisses));
    assert_string_equal(rec.last.loop_name, "link");
    assert_int_equal(rec.last.value, 20);
    assert_int_equal(rec.last.at, 200 * kMillisecond);
    // latched: more misses and more checks do not call the handler again
    loop.ticks(50, true);
    sup.step(300 * kMillisecond);
    sup.step(400 * kMillisecond);
    assert_int_equal(rec.calls, 1);
}

static void trips_when_a_loop_stops_ticking(void**) {
    FakeLoop healthy, stuck;
    Recorder rec;
    RateSupervisor sup(SupervisorConfig{}, rec);
    sup.watch("io", healthy.counters, kMillisecond);
    sup.watch("estimator", stuck.counters, 10 * kMillisecond);
    sup.step(0);
    for (int k = 1; k <= 20; ++k) {  // 2 s in 100 ms steps; the estimator ticks only at first
        healthy.ticks(100);
        if (k <= 3) stuck.ticks(10);
        sup.step(k * 100 * kMillisecond);
        if (k < 20) assert_false(sup.tripped());
    }
    assert_false(sup.tripped());  // 1.7 s without a tick: not yet
    healthy.ticks(100);
    sup.step(21 * 100 * kMillisecond);
    healthy.ticks(100);
    sup.step(22 * 100 * kMillisecond);
    healthy.ticks(100);
    sup.step(23 * 100 * kMillisecond);
    assert_true(sup.tripped());
    assert_int_equal(static_cast<int>(rec.last.reason), static_cast<int>(TripReason::kStall));
    assert_int_equal(rec.last.loop, 1);
    assert_int_equal(rec.last.value, 2 * kSecond);
    assert_int_equal(sup.health(1).rate_faults, 2);  // both complete windows were short
    assert_int_equal(sup.health(0).rate_faults, 0);
}

// SIGSTOP for 2 s then SIGCONT, in virtual time: the supervisor is frozen with the loops, and on
// resume the loops (higher priority) tick before it looks, so "no tick for stall_timeout" never
// holds. The gap the loops' counters recorded is what shows the stall.
static void trips_when_the_whole_process_was_frozen(void**) {
    LockstepRunner r(5);
    Nop io, link;
    const std::size_t a = r.add(io, kMillisecond, 0, 90, "io");
    const std::size_t b = r.add(link, kMillisecond, 0, 80, "link");
    Recorder rec;
    SupervisorConfig cfg;
    cfg.stall_timeout = 500 * kMillisecond;
    RateSupervisor sup(cfg, rec);
    sup.watch("io", r.counters(a), kMillisecond);
    sup.watch("link", r.counters(b), kMillisecond);
    r.add(sup, 10 * kMillisecond, 0, 10, "supervisor");
    r.run_for(kSecond);
    r.freeze(400 * kMillisecond);  // shorter than the stall length: seen, not tripped
    r.run_for(kSecond);
    assert_false(sup.tripped());
    assert_int_equal(r.counters(a).longest_gap.load(), 401 * kMillisecond);
    r.freeze(2 * kSecond);
    r.run_for(2 * kSecond + 20 * kMillisecond);
    assert_true(sup.tripped());
    assert_int_equal(rec.calls, 1);
    assert_int_equal(static_cast<int>(rec.last.reason), static_cast<int>(TripReason::kStall));
    assert_int_equal(rec.last.loop, 0);
    assert_int_equal(rec.last.value, 2001 * kMillisecond);  // last wake 1 ms before the freeze
    assert_int_equal(rec.last.at, 2 * kSecond);             // its own overdue release: it was frozen too
    // what the runner itself counted, as PeriodicRunner does: one overrun each freeze, never 20 in a row
    assert_int_equal(r.counters(a).overruns.load(), 2);
    assert_int_equal(r.counters(a).longest_miss_streak.load(), 1);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(healthy_1khz_loop_passes_every_window),
        cmocka_unit_test(rate_band_edges),
        cmocka_unit_test(trips_after_n_consecutive_misses_once),
        cmocka_unit_test(trips_when_a_loop_stops_ticking),
        cmocka_unit_test(trips_when_the_whole_process_was_frozen),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
