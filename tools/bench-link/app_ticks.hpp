// The applications' tick cost: master and slave (rt/app) in lockstep over the in-memory link,
// running the demo's scripted operator. Each product loop's step is timed on its own, and each
// box's emulated world (devices' physics, the operator, the objects) apart from them, so the
// product's cost is not hidden in the world's. Per 1 ms, a loop's time is one sample.
#pragma once

#include <string>
#include <vector>

namespace teleop::bench {

struct LoopTimes {
    std::string name;         // "slave/hand-io", ..., "slave/world", "master/falcon-io", ...
    bool world = false;       // the emulated world, not the product
    std::vector<double> us;   // one value per 1 ms tick (wall time of its steps in that ms)
};

struct AppTicks {
    std::vector<LoopTimes> loops;
    std::vector<double> master_us, slave_us;                 // a box's loops + world, per tick
    std::vector<double> master_device_us, slave_device_us;   // the device loop: world + driver I/O
    double lockstep_speedup = 0;  // simulated s per CPU s, both boxes with their devices, untimed
};

// Runs `seconds` of virtual time timed, then the same scenario again untimed for the speed-up;
// false with *error when the rig does not build.
bool app_ticks(double seconds, AppTicks* out, std::string* error);

}  // namespace teleop::bench
