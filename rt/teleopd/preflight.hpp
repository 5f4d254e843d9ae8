// `teleopd --check`: the pre-flight. Validates the config (already loaded) and reports the
// real-time environment and the devices, one line each: "ok" or what to fix.
#pragma once

#include "rt/config/config.hpp"

namespace teleop::teleopd {

// Prints the report to stdout; returns the number of lines that need fixing. as_unit (`teleopd
// --check --as-unit`): the limits, capabilities and file access the installed unit would have
// (its User=, LimitRTPRIO=, LimitMEMLOCK=, AmbientCapabilities=), not this process's.
int preflight(const config::TeleopConfig& cfg, bool as_unit = false);

}  // namespace teleop::teleopd
