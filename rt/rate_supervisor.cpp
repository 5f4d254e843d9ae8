#include "rt/rate_supervisor.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::rt {

RateSupervisor::RateSupervisor(const SupervisorConfig& config, TripHandler& handler)
    : config_(config), handler_(handler) {}

std::size_t RateSupervisor::watch(std::string name, const LoopCounters& counters, Nanos period) {
    Watched w;
    w.name = std::move(name);
    w.counters = &counters;
    const std::uint64_t expected =
        period > 0 ? static_cast<std::uint64_t>(config_.window / period) : 0;
    // At least one tick of slack: a window edge may fall either side of a release.
    const auto slack = std::max<std::uint64_t>(
        1, static_cast<std::uint64_t>(std::llround(static_cast<double>(expected) * config_.rate_tolerance)));
    w.health.expected_per_window = expected;
    w.health.min_per_window = expected > slack ? expected - slack : 0;
    w.health.max_per_window = expected + slack;
    loops_.push_back(std::move(w));
    return loops_.size() - 1;
}

void RateSupervisor::fire(TripReason reason, std::size_t loop, Nanos now, std::uint64_t value) noexcept {
    if (tripped_) return;
    tripped_ = true;
    trip_ = Trip{reason, loop, loops_[loop].name.c_str(), now, value};
    handler_.on_trip(trip_);
}

void RateSupervisor::step(Nanos now) noexcept {
    if (!started_) {
        started_ = true;
        window_start_ = now;
        for (auto& w : loops_) {
            w.window_start_ticks = w.last_ticks = w.counters->ticks.load(std::memory_order_acquire);
            w.last_progress = now;
        }
        return;
    }
    const bool window_done = now - window_start_ >= config_.window;
    for (std::size_t i = 0; i < loops_.size(); ++i) {
        Watched& w = loops_[i];
        const std::uint64_t ticks = w.counters->ticks.load(std::memory_order_acquire);
        const std::uint32_t streak = w.counters->longest_miss_streak.load(std::memory_order_relaxed);
        if (config_.trip_after_misses > 0 && streak >= config_.trip_after_misses) {
            fire(TripReason::kDeadlineMisses, i, now, streak);
        }
        const Nanos gap = w.counters->longest_gap.load(std::memory_order_relaxed);
        if (ticks != w.last_ticks) {
            w.last_ticks = ticks;
            w.last_progress = now;
        } else if (now - w.last_progress >= config_.stall_timeout) {
            fire(TripReason::kStall, i, now, static_cast<std::uint64_t>(now - w.last_progress));
        }
        if (gap >= config_.stall_timeout) fire(TripReason::kStall, i, now, static_cast<std::uint64_t>(gap));
        if (window_done) {
            LoopHealth& h = w.health;
            h.last_window_ticks = ticks - w.window_start_ticks;
            h.rate_ok = h.last_window_ticks >= h.min_per_window && h.last_window_ticks <= h.max_per_window;
            if (!h.rate_ok) ++h.rate_faults;
            ++h.windows;
            w.window_start_ticks = ticks;
        }
    }
    // A supervisor that was itself held up restarts its window instead of closing several at once.
    if (window_done) window_start_ = now - window_start_ >= 2 * config_.window ? now : window_start_ + config_.window;
}

}  // namespace teleop::rt
