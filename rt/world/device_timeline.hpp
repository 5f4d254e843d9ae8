// An emulated device's own time line, mapped onto loop time. The device's start-up (HI, firmware
// probe) ran its virtual time ahead on its own; at the first loop tick the offset is fixed so the
// device's next tick lands on the next whole millisecond after where start-up left it, and from then
// on loop time and device time advance together (CLOCK_MONOTONIC or the lockstep runner's).
#pragma once

#include "rt/time.hpp"

namespace teleop::world {

class DeviceTimeline {
public:
    rt::Nanos map(rt::Nanos loop_now, rt::Nanos device_now) noexcept {
        if (!fixed_) {
            offset_ = loop_now - (device_now / rt::kMillisecond + 1) * rt::kMillisecond;
            fixed_ = true;
        }
        return loop_now - offset_;
    }

private:
    bool fixed_ = false;
    rt::Nanos offset_ = 0;
};

}  // namespace teleop::world
