// The lockstep runner: the same Steps as the real-time runner, in virtual time, as fast as the CPU
// allows. Each loop is released at phase + k * period exactly (integer ns, no accumulated error),
// and the releases of all loops are merged in time order. Loops due at the same instant run in
// priority order (higher first, as SCHED_FIFO on one CPU would run them); loops of equal priority
// due together run in an order drawn from the seed, so a test can explore interleavings and still
// replay any one of them exactly. Same seed, same steps: the same sequence of step calls.
//
// freeze(d) simulates the whole process stopped for d (SIGSTOP, a VM pause): nothing runs until
// the clock reaches the end of the freeze; then every loop that was due wakes there, late, calls
// its step with the overdue release as `now` and skips the releases already passed, exactly as
// PeriodicRunner's skip-ahead does after a real freeze (one overrun, the rest missed_releases).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "rt/clocks.hpp"
#include "rt/loop_config.hpp"
#include "rt/loop_counters.hpp"
#include "rt/step.hpp"

namespace teleop::rt {

class LockstepRunner {
public:
    explicit LockstepRunner(std::uint64_t seed, Nanos start = 0);

    // Start-up only; returns the loop's index. Reads the config's name, period (must be
    // positive), phase and priority, so a box's loops are described once for both runners.
    std::size_t add(Step& step, const LoopConfig& config);
    // The same, spelled out (unit tests of the runner itself).
    std::size_t add(Step& step, Nanos period, Nanos phase = 0, int priority = 0, std::string name = "loop",
                    Step* after = nullptr, Nanos after_offset = 0);

    // Runs every release strictly before t_end, then leaves the clock at t_end. Allocation-free.
    void run_until(Nanos t_end) noexcept;
    void run_for(Nanos duration) noexcept { run_until(clock_.now() + duration); }
    void freeze(Nanos duration) noexcept { resume_at_ = std::max(resume_at_, clock_.now() + duration); }

    VirtualClock& clock() { return clock_; }
    const VirtualClock& clock() const { return clock_; }
    std::uint64_t seed() const { return seed_; }
    std::size_t size() const { return loops_.size(); }
    const LoopCounters& counters(std::size_t i) const { return loops_.at(i)->counters; }
    const std::string& name(std::size_t i) const { return loops_.at(i)->name; }

private:
    struct Loop {
        Step* step;
        Nanos period;
        Nanos phase;
        int priority;
        std::string name;
        std::uint64_t k = 0;  // releases done
        LoopCounters counters;
        Step* after = nullptr;  // LoopConfig::after: due at after_at once the release has run
        Nanos after_offset = 0;
        bool after_due = false;
        Nanos after_at = 0;
        Nanos next() const { return after_due ? after_at : phase + static_cast<Nanos>(k) * period; }
    };
    std::uint64_t next_random() noexcept;

    std::uint64_t seed_;
    std::uint64_t rng_state_;
    Nanos start_;
    VirtualClock clock_;
    Nanos resume_at_ = 0;  // no loop wakes before this (freeze)
    std::vector<std::unique_ptr<Loop>> loops_;
    std::vector<Loop*> due_;  // scratch, sized in add()
};

}  // namespace teleop::rt
