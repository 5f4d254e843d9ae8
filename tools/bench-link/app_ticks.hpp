// The applications' tick cost: master and slave (rt/app) in lockstep over the in-memory link,
// running the demo's scripted operator, each loop's step timed; per 1 ms the sum over a box's
// loops is one "tick". The device loops include the emulated devices' physics.
#pragma once

#include <string>
#include <vector>

namespace teleop::bench {

struct AppTicks {
    std::vector<double> master_us, slave_us;  // one value per 1 ms tick
    std::vector<double> master_device_us, slave_device_us;  // the device loop alone (driver + emulator)
};

// Runs `seconds` of virtual time; false with *error when the rig does not build.
bool app_ticks(double seconds, AppTicks* out, std::string* error);

}  // namespace teleop::bench
