// Readiness for tests that run real threads or processes: poll a condition with a generous bound
// instead of sleeping a guessed time and asserting after it.
#pragma once

#include <ctime>

namespace teleop::test {

// Polls cond() every millisecond until it holds (true) or bound_s seconds of CLOCK_MONOTONIC
// passed (false). The bound is a limit for a broken run, never the expected duration.
template <class Cond>
bool wait_until(Cond cond, double bound_s) {
    timespec t0{}, now{};
    clock_gettime(CLOCK_MONOTONIC, &t0);
    const timespec ms{0, 1'000'000};
    for (;;) {
        if (cond()) return true;
        clock_gettime(CLOCK_MONOTONIC, &now);
        if (static_cast<double>(now.tv_sec - t0.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec - t0.tv_nsec) > bound_s)
            return cond();
        nanosleep(&ms, nullptr);
    }
}

}  // namespace teleop::test
