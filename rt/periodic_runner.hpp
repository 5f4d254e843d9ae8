// The real-time runner: one thread per loop, each releasing its Step on an absolute grid
// start + phase + k * period with clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME), so the
// schedule never drifts with wake-up jitter. Each tick: sleep to the release, read the clock
// (wake-up latency = wake - release, into a 1 µs histogram as cyclictest bins it), call
// step(release), read the clock again (execution time = end - wake).
//
// Overrun policy: SKIP AHEAD. A tick overran when its step finished after the next release. Then
// the runner counts one overrun, drops every release that already passed (counted in
// missed_releases) and sleeps to the first release still in the future; it never runs the step
// back to back to catch up. Why: a step does device I/O, and a burst of catch-up ticks would send
// set-points to the puck or the Falcon with stale inputs, microseconds apart, which is worse for
// the physics than one missing tick; every release stays on the grid, so `now` values remain
// comparable with the lockstep runner's; and the supervisor sees the misses as counters.
//
// After start() nothing in the thread allocates: the stack is an mmap'ed block prefaulted before
// the thread exists, histograms are sized in add(), counters are atomics.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "rt/histogram.hpp"
#include "rt/loop_config.hpp"
#include "rt/loop_counters.hpp"
#include "rt/process.hpp"
#include "rt/step.hpp"

namespace teleop::rt {

class PeriodicRunner {
public:
    explicit PeriodicRunner(const RtPlan& plan);
    ~PeriodicRunner();  // stops and joins
    PeriodicRunner(const PeriodicRunner&) = delete;
    PeriodicRunner& operator=(const PeriodicRunner&) = delete;

    // Start-up only (before start()); returns the loop's index.
    std::size_t add(Step& step, const LoopConfig& config);
    // Creates the threads and releases them together; "" on success, else what failed and why.
    std::string start();
    void stop() noexcept;  // asks every loop to end after its current tick
    void join();
    bool finished() const;  // every loop has ended (max_ticks reached or stopped)

    std::size_t size() const { return loops_.size(); }
    const LoopConfig& config(std::size_t i) const;
    const LoopCounters& counters(std::size_t i) const;  // live, from any thread
    int tid(std::size_t i) const;                       // kernel thread id once running
    int priority(std::size_t i) const;                  // the priority actually applied (0: OTHER)
    // Complete only after join().
    const Histogram& latency(std::size_t i) const;
    const Histogram& exec_time(std::size_t i) const;

    struct Loop;

private:
    RtPlan plan_;
    std::vector<std::unique_ptr<Loop>> loops_;
    std::atomic<bool> stop_{false};
    std::atomic<int> go_{0};
    std::atomic<Nanos> start_time_{0};
    bool started_ = false;
};

}  // namespace teleop::rt
