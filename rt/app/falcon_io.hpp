// The master's device loop (highest priority): the Falcon driver's 1 kHz USB tick, with the
// emulated Falcon (and the scripted operator's hand holding its grip) in front of it when there is
// no real one. Publishes the grip every tick, applies the newest force from the control loop; if
// the control loop goes quiet for `force_timeout`, the force goes to zero here, at the device.
#pragma once

#include "drivers/falcon/falcon_driver.hpp"
#include "drivers/falcon_emu/falcon_emulator.hpp"
#include "ipc/spsc_ring.hpp"
#include "rt/app/device_timeline.hpp"
#include "rt/app/messages.hpp"
#include "rt/step.hpp"

namespace teleop::app {

using GripRing = ipc::SpscRing<GripSample, 64>;
using ForceRing = ipc::SpscRing<ForceCommand, 64>;
using OperatorRing = ipc::SpscRing<OperatorCommand, 64>;

// The emulated Falcon on its own virtual time line, mapped onto loop time.
struct EmulatedFalcon {
    falcon_emu::FalconEmulator device;
    DeviceTimeline timeline;
    explicit EmulatedFalcon(const falcon_emu::EmulatorConfig& cfg) : device(cfg) {}
    rt::Nanos device_time(rt::Nanos now) noexcept { return timeline.map(now, device.now()); }
};

struct FalconIoCounters {
    std::uint64_t ticks = 0;
    std::uint64_t samples_dropped = 0;
    std::uint64_t force_timeouts = 0;  // ticks the force was zeroed for want of a fresh command
};

class FalconIo final : public rt::Step {
public:
    FalconIo(falcon::FalconDriver& driver, EmulatedFalcon* emulated, GripRing& out, ForceRing& in,
             OperatorRing* operator_in, rt::Nanos force_timeout = 20 * rt::kMillisecond) noexcept
        : driver_(driver), emulated_(emulated), out_(out), in_(in), operator_in_(operator_in),
          force_timeout_(force_timeout) {}

    void step(rt::Nanos now) noexcept override;
    const FalconIoCounters& counters() const noexcept { return counters_; }

private:
    falcon::FalconDriver& driver_;
    EmulatedFalcon* emulated_;
    GripRing& out_;
    ForceRing& in_;
    OperatorRing* operator_in_;
    rt::Nanos force_timeout_;
    rt::Nanos last_force_ = 0;
    bool have_force_ = false;
    ForceCommand force_{};
    FalconIoCounters counters_;
};

}  // namespace teleop::app
