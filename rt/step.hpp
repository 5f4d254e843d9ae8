// The one design rule: every loop body is a step function. A Step has no clock, sleep or thread of
// its own; the real-time runner calls it from a SCHED_FIFO thread on an absolute 1 kHz timer, the
// lockstep runner calls it in virtual time. Both pass the tick's scheduled time, not the wake time,
// so a step sees the same `now` sequence in both worlds.
#pragma once

#include "rt/time.hpp"

namespace teleop::rt {

class Step {
public:
    virtual ~Step() = default;
    // Called once per period. Must not allocate, lock, block (beyond its own device or socket
    // I/O) or throw.
    virtual void step(Nanos now) noexcept = 0;
};

}  // namespace teleop::rt
