// bench-link's §1 figures (issue 16): the haptic loop's end-to-end delay in lockstep, exact in
// ticks with each stage's share (rt/world/haptic_delay.hpp). Prints `key: value` lines.
#pragma once

#include <cstdint>

namespace teleop::bench {

// false when the probe failed (its reason on stderr).
bool print_haptic_delay_lockstep(std::uint64_t runner_seed = 42);

}  // namespace teleop::bench
