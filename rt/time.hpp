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
// Rounds to the nearest nanosecond: s * 1e9 is inexact in binary (0.000065 s gives
// 64999.99999999999), and truncating would make a configured duration 1 ns short.
constexpr Nanos from_seconds(double s) { return static_cast<Nanos>(s < 0 ? s * 1e9 - 0.5 : s * 1e9 + 0.5); }

// A source of "now" for code that is not itself a step (start-up sequences, tools).
class Clock {
public:
    virtual ~Clock() = default;
    virtual Nanos now() const = 0;
};

}  // namespace teleop::rt
