// Time as the loops see it: signed nanoseconds on one monotonic time line. The real-time runner
// reads CLOCK_MONOTONIC; the lockstep runner hands out virtual time. Step functions never read a
// clock of their own, which is what lets one test drive them deterministically.
#pragma once

#include <cstdint>

namespace teleop::rt {

using Nanos = std::int64_t;

inline constexpr Nanos kMicrosecond = 1'000;
inline constexpr Nanos kMillisecond = 1'000'000;
inline constexpr Nanos kSecond = 1'000'000'000;

constexpr double to_seconds(Nanos t) { return static_cast<double>(t) * 1e-9; }
constexpr Nanos from_seconds(double s) { return static_cast<Nanos>(s * 1e9); }

// A source of "now" for code that is not itself a step (start-up sequences, tools).
class Clock {
public:
    virtual ~Clock() = default;
    virtual Nanos now() const = 0;
};

}  // namespace teleop::rt
