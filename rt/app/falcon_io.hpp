// The master's device loop (highest priority): the Falcon driver's 1 kHz USB tick on the device's
// time (DeviceClock). Publishes the grip every tick, applies the newest force from the control loop; if
// the control loop goes quiet for `force_timeout`, the force goes to zero here, at the device.
#pragma once

#include "drivers/falcon/falcon_driver.hpp"
#include "rt/app/device_clock.hpp"
#include "rt/app/messages.hpp"
#include "rt/step.hpp"

namespace teleop::app {

// The delay of force f written at `now`, from its lineage, each stage's share (zero: no lineage).
HapticLineage haptic_lineage(const ForceCommand& f, rt::Nanos now) noexcept;

struct FalconIoCounters {
    std::uint64_t ticks = 0;
    std::uint64_t samples_dropped = 0;
    std::uint64_t force_timeouts = 0;  // ticks the force was zeroed for want of a fresh command
};

class FalconIo final : public rt::Step {
public:
    FalconIo(falcon::FalconDriver& driver, DeviceClock& clock, GripRing& out, ForceRing& in,
             rt::Nanos force_timeout = 20 * rt::kMillisecond) noexcept
        : driver_(driver), clock_(clock), out_(out), in_(in), force_timeout_(force_timeout) {}

    void step(rt::Nanos now) noexcept override;
    const FalconIoCounters& counters() const noexcept { return counters_; }
    // The newest force command from the control loop, the one this tick handed to the driver
    // (unless the timeout zeroed it): where a haptic-delay probe sees the force leave.
    const ForceCommand& force() const noexcept { return force_; }
    // The lineage of the force this tick wrote (grip 0: none): which grip sample it reflects.
    const HapticLineage& lineage() const noexcept { return lineage_; }

private:
    falcon::FalconDriver& driver_;
    DeviceClock& clock_;
    GripRing& out_;
    ForceRing& in_;
    rt::Nanos force_timeout_;
    rt::Nanos last_force_ = 0;
    bool have_force_ = false;
    ForceCommand force_{};
    HapticLineage lineage_{};
    FalconIoCounters counters_;
};

}  // namespace teleop::app
