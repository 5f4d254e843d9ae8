// One loop's description, the same for both runners (PeriodicRunner in real time, LockstepRunner
// in virtual time): name, period and phase of its release grid, scheduling. The lockstep runner
// reads name, period, phase and priority; the rest is the real-time runner's.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "rt/step.hpp"
#include "rt/time.hpp"

namespace teleop::rt {

struct LoopConfig {
    std::string name = "loop";           // thread name (first 15 characters)
    Nanos period = kMillisecond;
    Nanos phase = 0;                     // first release = runner start + phase
    int priority = 0;                    // SCHED_FIFO priority; 0 or a plan without FIFO: SCHED_OTHER
    int cpu = -1;                        // pin to this CPU; -1: no pinning
    std::uint64_t max_ticks = 0;         // the loop ends itself after this many ticks; 0: at stop()
    bool ends_run = false;               // reaching max_ticks stops every loop (cyclictest's -l)
    std::size_t latency_bins = 1000;     // 1 µs bins; later wake-ups count as overflows
    Nanos exec_bin = 100;                // execution-time bin width (ns)
    std::size_t exec_bins = 20000;
    std::size_t stack_bytes = 256u << 10;
    // A second release in the same thread, `after_offset` after each release (0 < offset < period):
    // the device loop's half that must follow the control loop's output of the same tick (the
    // hand's set-points after slave control, docs/performance.md §1), on the thread that owns the
    // device. Same priority; not timed on its own (its ticks count in the loop's).
    Step* after = nullptr;
    Nanos after_offset = 0;
};

// A step with its loop: what an application hands to either runner (`runner.add(*l.step, l.config)`).
struct StepLoop {
    Step* step = nullptr;
    LoopConfig config;
};

// The tick rate of a loop of this period, for code that counts time in ticks (control/).
constexpr double rate_hz(Nanos period) { return static_cast<double>(kSecond) / static_cast<double>(period); }

}  // namespace teleop::rt
