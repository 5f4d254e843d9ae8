// The names of each box's loops in the order teleopd hands them to its runner: the box's own
// loops (MasterApp::loops(), SlaveApp::loops()), then teleopd's supervisor and chores. Index i is
// the `_i` of the "loops" telemetry channel's fields (latency_us_i, ticks_i, ...), so the viewer
// can say which loop a column is; teleopd refuses to start if its runner's order differs.
#pragma once

#include <cstddef>
#include <string_view>

namespace teleop::app {

inline constexpr const char* kSupervisorLoop = "supervisor";
inline constexpr const char* kChoresLoop = "chores";
inline constexpr const char* kMasterLoops[] = {"falcon-io", "master-link", kSupervisorLoop, kChoresLoop};
inline constexpr const char* kSlaveLoops[] = {"hand-io", "slave-link", "estimator", kSupervisorLoop, kChoresLoop};

// The name of loop i of the box whose control channel is `box` ("master" or "slave"); nullptr
// past its loops or for another box.
inline const char* loop_name(std::string_view box, std::size_t i) noexcept {
    if (box == "master") return i < std::size(kMasterLoops) ? kMasterLoops[i] : nullptr;
    if (box == "slave") return i < std::size(kSlaveLoops) ? kSlaveLoops[i] : nullptr;
    return nullptr;
}

}  // namespace teleop::app
