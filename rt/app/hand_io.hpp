// The slave's device loop (highest priority): the BarrettHand driver's 1 kHz CAN tick, with the
// emulated hand in front of it when there is no real one. It publishes every tick's readings and
// applies the newest set-point from the control loop; it never waits for that loop.
#pragma once

#include "drivers/barrett/hand.hpp"
#include "ipc/spsc_ring.hpp"
#include "rt/app/emulated_hand.hpp"
#include "rt/app/messages.hpp"
#include "rt/step.hpp"

namespace teleop::app {

using HandSampleRing = ipc::SpscRing<HandSample, 256>;  // 256 ms: rides out a stalled control loop
using HandSetpointRing = ipc::SpscRing<HandSetpoint, 64>;

struct HandIoCounters {
    std::uint64_t ticks = 0;
    std::uint64_t samples_dropped = 0;  // control loop did not keep up: ring full
    std::uint64_t setpoints = 0;
};

class HandIo final : public rt::Step {
public:
    // emulated: nullptr on the rig.
    HandIo(barrett::Hand& hand, EmulatedHand* emulated, HandSampleRing& out, HandSetpointRing& in) noexcept
        : hand_(hand), emulated_(emulated), out_(out), in_(in) {}

    void step(rt::Nanos now) noexcept override;
    const HandIoCounters& counters() const noexcept { return counters_; }

private:
    barrett::Hand& hand_;
    EmulatedHand* emulated_;
    HandSampleRing& out_;
    HandSetpointRing& in_;
    HandSetpoint setpoint_{};
    HandAction applied_ = HandAction::kHold;
    std::array<double, kAxes> held_{};
    bool have_held_ = false;
    HandIoCounters counters_;
};

}  // namespace teleop::app
