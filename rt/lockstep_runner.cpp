#include "rt/lockstep_runner.hpp"

#include <algorithm>

namespace teleop::rt {

LockstepRunner::LockstepRunner(std::uint64_t seed, Nanos start)
    : seed_(seed), rng_state_(seed), start_(start), clock_(start) {}

std::size_t LockstepRunner::add(Step& step, const LoopConfig& config) {
    return add(step, config.period, config.phase, config.priority, config.name, config.after, config.after_offset);
}

std::size_t LockstepRunner::add(Step& step, Nanos period, Nanos phase, int priority, std::string name, Step* after,
                                Nanos after_offset) {
    if (period <= 0) period = 1;  // a non-positive period would never advance; one ns is explicit
    auto loop = std::make_unique<Loop>();
    loop->step = &step;
    loop->period = period;
    // A loop added after the runner moved on starts at its first release not in the past.
    loop->phase = std::max(start_ + phase, clock_.now());
    loop->priority = priority;
    loop->name = std::move(name);
    loop->after = after;
    loop->after_offset = after_offset;
    loops_.push_back(std::move(loop));
    due_.reserve(loops_.size());
    return loops_.size() - 1;
}

// SplitMix64 (Steele, Lea, Flood 2014): tiny, full-period, good enough to order ties.
std::uint64_t LockstepRunner::next_random() noexcept {
    std::uint64_t z = (rng_state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

void LockstepRunner::run_until(Nanos t_end) noexcept {
    const auto wake_of = [this](const Loop& l) { return std::max(l.next(), resume_at_); };
    for (;;) {
        Nanos t = t_end;
        for (const auto& l : loops_) t = std::min(t, wake_of(*l));
        if (t >= t_end) break;
        due_.clear();
        for (const auto& l : loops_) {
            if (wake_of(*l) == t) due_.push_back(l.get());
        }
        // Seeded shuffle first, then a stable insertion sort by priority (std::stable_sort may
        // allocate a buffer): ties keep the shuffled order.
        for (std::size_t i = due_.size(); i > 1; --i) {
            std::swap(due_[i - 1], due_[next_random() % i]);
        }
        for (std::size_t i = 1; i < due_.size(); ++i) {
            for (std::size_t j = i; j > 0 && due_[j - 1]->priority < due_[j]->priority; --j) {
                std::swap(due_[j - 1], due_[j]);
            }
        }
        clock_.advance_to(t);
        for (Loop* l : due_) {
            if (l->after_due) {  // the loop's second release (LoopConfig::after)
                l->after_due = false;
                l->after->step(l->after_at);
                continue;
            }
            const Nanos release = l->next();
            l->step->step(release);
            // Steps take no virtual time, so only a freeze makes a tick late; it then skips ahead.
            const Nanos next = release + l->period;
            const bool overran = t > next;
            const std::uint64_t skipped = overran ? static_cast<std::uint64_t>((t - next) / l->period) + 1 : 0;
            l->k += 1 + skipped;
            l->counters.on_tick(t - release, overran, skipped, t);
            if (l->after != nullptr) {
                l->after_due = true;
                l->after_at = std::max(release + l->after_offset, t);  // late after a freeze: at once
            }
        }
    }
    clock_.advance_to(t_end);
}

}  // namespace teleop::rt
