// Rate supervisor, after Crazyflie's: every window (1 s) it checks that each watched loop really
// ticked at its rate (1 kHz: 997..1003 ticks, tolerance 0.3 %), and it trips once, latched, when a
// loop misses `trip_after_misses` deadlines in a row (libfranka stops after 20 lost cycles) or
// stalls for `stall_timeout` (Crazyflie asserts after a 2 s block). A stall is seen two ways: the
// loop stops ticking while the supervisor runs, or the loop's LoopCounters show a gap between two
// ticks that long. The second catches a frozen process (SIGSTOP, a VM pause): the supervisor was
// frozen too, and on resume the loops tick again before it looks. The supervisor is
// itself a Step: the real-time runner drives it in its own lower-priority loop, the lockstep
// runner in virtual time. It reads the loops' LoopCounters only; it never touches their threads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "rt/loop_counters.hpp"
#include "rt/step.hpp"

namespace teleop::rt {

struct SupervisorConfig {
    Nanos window = kSecond;
    double rate_tolerance = 0.003;
    std::uint32_t trip_after_misses = 20;
    Nanos stall_timeout = 2 * kSecond;  // teleopd: rt.stall_trip_ms
};

enum class TripReason { kDeadlineMisses, kStall };

struct Trip {
    TripReason reason;
    std::size_t loop;
    const char* loop_name;
    Nanos at;              // supervisor time of detection
    std::uint64_t value;   // consecutive misses, or the stall's length (ns)
};

class TripHandler {
public:
    virtual ~TripHandler() = default;
    virtual void on_trip(const Trip& trip) noexcept = 0;  // called once, from the supervisor's step
};

struct LoopHealth {
    std::uint64_t expected_per_window = 0;
    std::uint64_t min_per_window = 0;
    std::uint64_t max_per_window = 0;
    std::uint64_t last_window_ticks = 0;
    std::uint64_t windows = 0;        // complete windows checked
    std::uint64_t rate_faults = 0;    // windows outside [min, max]
    bool rate_ok = true;              // the last window was inside
};

class RateSupervisor final : public Step {
public:
    RateSupervisor(const SupervisorConfig& config, TripHandler& handler);

    // Start-up only; returns the watched loop's index.
    std::size_t watch(std::string name, const LoopCounters& counters, Nanos period);

    // Call at 10 Hz or faster; the window and stall clocks are this `now`.
    void step(Nanos now) noexcept override;

    bool tripped() const { return tripped_; }
    const Trip& trip() const { return trip_; }
    const LoopHealth& health(std::size_t i) const { return loops_.at(i).health; }

private:
    struct Watched {
        std::string name;
        const LoopCounters* counters;
        LoopHealth health;
        std::uint64_t window_start_ticks = 0;
        std::uint64_t last_ticks = 0;
        Nanos last_progress = 0;
    };
    void fire(TripReason reason, std::size_t loop, Nanos now, std::uint64_t value) noexcept;

    SupervisorConfig config_;
    TripHandler& handler_;
    std::vector<Watched> loops_;
    bool started_ = false;
    Nanos window_start_ = 0;
    bool tripped_ = false;
    Trip trip_{};
};

}  // namespace teleop::rt
