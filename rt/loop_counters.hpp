// Live counters of one periodic loop. Exactly one thread writes them (the loop's own thread, or
// the lockstep runner); any thread may read them (supervisor, status display, telemetry). Each
// field is a relaxed atomic: readers need the values, not an ordering with other data, and a
// single writer can update with load+store instead of a locked read-modify-write.
#pragma once

#include <atomic>
#include <cstdint>

#include "rt/latency_bins.hpp"
#include "rt/time.hpp"

namespace teleop::rt {

struct LoopCounters {
    std::atomic<std::uint64_t> ticks{0};
    // A tick overran when its step finished after the next release; the runner then skips the
    // releases already passed (see periodic_runner.hpp) and counts them here.
    std::atomic<std::uint64_t> overruns{0};
    std::atomic<std::uint64_t> missed_releases{0};
    std::atomic<std::uint32_t> miss_streak{0};          // consecutive overrun ticks, now
    std::atomic<std::uint32_t> longest_miss_streak{0};  // the longest such run so far
    // Wake-up latency of the last tick and its extremes, for live displays (ns).
    std::atomic<Nanos> last_latency{0};
    std::atomic<Nanos> min_latency{0};
    std::atomic<Nanos> max_latency{0};
    std::atomic<Nanos> latency_sum{0};
    // Time between consecutive wake-ups (ns): about one period when healthy. A frozen process
    // (SIGSTOP, a VM pause, a step blocked in I/O) shows here after it resumes, even when the
    // supervisor, frozen too, never saw a moment without ticks.
    std::atomic<Nanos> last_wake{0};
    std::atomic<Nanos> longest_gap{0};
    // Every wake-up's latency, binned (rt/latency_bins.hpp): the distribution a reader can diff
    // between two moments while the loop runs.
    LatencyBins latency_bins;

    // Writer side: one tick's outcome; `wake` is the clock when the tick started.
    void on_tick(Nanos latency, bool overran, std::uint64_t skipped, Nanos wake) noexcept {
        constexpr auto r = std::memory_order_relaxed;
        const std::uint64_t n = ticks.load(r);
        if (n != 0 && wake - last_wake.load(r) > longest_gap.load(r)) longest_gap.store(wake - last_wake.load(r), r);
        last_wake.store(wake, r);
        if (n == 0 || latency < min_latency.load(r)) min_latency.store(latency, r);
        if (n == 0 || latency > max_latency.load(r)) max_latency.store(latency, r);
        last_latency.store(latency, r);
        latency_sum.store(latency_sum.load(r) + latency, r);
        latency_bins.record(latency);
        if (overran) {
            overruns.store(overruns.load(r) + 1, r);
            missed_releases.store(missed_releases.load(r) + skipped, r);
            const std::uint32_t streak = miss_streak.load(r) + 1;
            miss_streak.store(streak, r);
            if (streak > longest_miss_streak.load(r)) longest_miss_streak.store(streak, r);
        } else if (miss_streak.load(r) != 0) {
            miss_streak.store(0, r);
        }
        ticks.store(n + 1, std::memory_order_release);
    }
};

}  // namespace teleop::rt
