// teleopd's non-real-time chores as a step of their own loop (`rt.telemetry`, SCHED_OTHER by
// default, 10 Hz): the signals, the link's drop and event log lines, the CAN log flush, the "loops"
// and "latency" telemetry channels, and watching for every reason to stop. What logs, allocates or is not
// async-signal-safe lives here, never on a 1 kHz loop. The main thread only waits for the stop
// this step decides (wait()), then stops the loops and reports why.
#pragma once

#include <atomic>
#include <csignal>

#include "ipc/link/drop_log.hpp"
#include "rt/periodic_runner.hpp"
#include "rt/step.hpp"
#include "rt/teleopd/box.hpp"
#include "rt/teleopd/journal.hpp"

namespace teleop::teleopd {

enum class Stop { kNone, kSignal, kCommand, kScript, kTrip, kTruncated, kFault, kDuration };

inline constexpr rt::Nanos kChoresPeriod = 100 * rt::kMillisecond;

struct ChoresInputs {
    Box* box = nullptr;
    const rt::PeriodicRunner* runner = nullptr;  // its loops' counters, for the "loops" channel
    const std::atomic<bool>* tripped = nullptr;  // set by the supervisor's trip handler
    sigset_t signals;                            // blocked in every thread; taken here by sigtimedwait
    const volatile sig_atomic_t* start_signal = nullptr;  // noted by the start-up handler
    rt::Nanos duration = 0;                      // stop after this long; 0: never
    Journal* journal = nullptr;                  // the operator's lines beyond the link's (optional)
};

class Chores final : public rt::Step {
public:
    explicit Chores(const ChoresInputs& in) : in_(in) {}
    void step(rt::Nanos now) noexcept override;
    // Blocks the caller until the first stop condition (no polling, no lost wake-up).
    Stop wait() const noexcept;
    int signal() const noexcept { return signal_.load(std::memory_order_acquire); }

private:
    bool take_signals() noexcept;  // true: a stop signal came
    void publish_loops(rt::Nanos now) noexcept;
    void publish_latency(rt::Nanos now) noexcept;  // the "latency" channel: every loop's LatencyBins
    void stop(Stop why) noexcept;

    ChoresInputs in_;
    link::DropReporter drops_;
    rt::Nanos t0_ = -1;
    std::atomic<int> stop_{static_cast<int>(Stop::kNone)};
    std::atomic<int> signal_{0};
};

}  // namespace teleop::teleopd
