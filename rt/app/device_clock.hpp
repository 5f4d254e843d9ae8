// The time a device driver runs on, for a loop's release time. On the rig a device's time is loop
// time (CLOCK_MONOTONIC); an emulated device keeps its own virtual time line, and whoever provides
// the device (the emulated world, rt/world/) provides its clock. The I/O loops ask; they never
// learn which it is.
#pragma once

#include "rt/time.hpp"

namespace teleop::app {

class DeviceClock {
public:
    virtual ~DeviceClock() = default;
    virtual rt::Nanos device_time(rt::Nanos loop_now) noexcept = 0;
};

// The rig's: device time is loop time.
class LoopTime final : public DeviceClock {
public:
    rt::Nanos device_time(rt::Nanos loop_now) noexcept override { return loop_now; }
};

}  // namespace teleop::app
