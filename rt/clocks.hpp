// The two time sources: CLOCK_MONOTONIC (monotonic_now) for the real-time runner and tools, and
// the virtual clock the lockstep runner advances (an rt::Clock, for start-up code and tests that
// need the lockstep time). Steps never read either; they get `now` passed in.
#pragma once

#include <ctime>

#include "rt/time.hpp"

namespace teleop::rt {

inline Nanos monotonic_now() noexcept {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<Nanos>(ts.tv_sec) * kSecond + ts.tv_nsec;
}

inline timespec to_timespec(Nanos t) noexcept {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(t / kSecond);
    ts.tv_nsec = static_cast<long>(t % kSecond);
    return ts;
}

// Only the lockstep runner (or a test) moves it; time never goes backwards.
class VirtualClock final : public Clock {
public:
    explicit VirtualClock(Nanos start = 0) : now_(start) {}
    Nanos now() const override { return now_; }
    void advance_to(Nanos t) noexcept {
        if (t > now_) now_ = t;
    }

private:
    Nanos now_;
};

}  // namespace teleop::rt
