// The slave's device loop (highest priority): the BarrettHand driver's 1 kHz CAN tick on the
// device's time (DeviceClock). It publishes every tick's readings at its release and, in its
// second release (setpoints(), after slave control of the same tick), applies the newest set-point
// from the control loop; it never waits for that loop.
#pragma once

#include "drivers/barrett/hand.hpp"
#include "rt/app/device_clock.hpp"
#include "rt/app/messages.hpp"
#include "rt/step.hpp"

namespace teleop::app {

struct HandIoCounters {
    std::uint64_t ticks = 0;
    std::uint64_t samples_dropped = 0;  // control loop did not keep up: ring full
    std::uint64_t setpoints = 0;           // set-point releases that found a new set-point
    std::uint64_t setpoint_releases = 0;   // the tick's second half (set-points sent), all of them
};

class HandIo final : public rt::Step {
public:
    HandIo(barrett::Hand& hand, DeviceClock& clock, HandSampleRing& out, HandSetpointRing& in) noexcept
        : hand_(hand), clock_(clock), out_(out), in_(in) {}

    // The tick's first half: collect the replies, send the request, publish the sample.
    void step(rt::Nanos now) noexcept override;
    // The second half, on the same thread after slave control (LoopConfig::after): the newest
    // set-point, applied and sent in this tick's slots (docs/performance.md §1).
    rt::Step& setpoints() noexcept { return setpoints_step_; }
    const HandIoCounters& counters() const noexcept { return counters_; }

private:
    struct SetpointsStep final : rt::Step {
        explicit SetpointsStep(HandIo& owner) noexcept : io(owner) {}
        void step(rt::Nanos now) noexcept override { io.apply_setpoint(now); }
        HandIo& io;
    };
    void apply_setpoint(rt::Nanos now) noexcept;
    void trace_strain(rt::Nanos now) noexcept;
    SetpointsStep setpoints_step_{*this};

    barrett::Hand& hand_;
    DeviceClock& clock_;
    HandSampleRing& out_;
    HandSetpointRing& in_;
    HandSetpoint setpoint_{};
    HandAction applied_ = HandAction::kHold;
    std::array<double, kAxes> held_{};
    bool have_held_ = false;
    // The lineage (docs/performance.md §1): the set-points of the last few set-point releases with
    // their send times; a strain reading answers the newest sent before its GET SG was requested
    // (the CAN schedule: 2 ticks after an even tick's SET P F1, 3 after an odd tick's F2/F3).
    struct Sent {
        rt::Nanos at = 0;
        SlaveLineage lineage;
    };
    std::array<Sent, 4> sent_{};
    std::size_t sent_next_ = 0;
    std::uint64_t strain_replies_ = 0;  // the driver's count at the last tick: a change is a new reading
    SlaveLineage strain_lineage_{};
    HandIoCounters counters_;
};

}  // namespace teleop::app
