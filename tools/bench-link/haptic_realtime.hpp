// Issue 16 §1 in real time: the haptic loop's delay across two teleopd processes on loopback, from
// the lineage each force carries (docs/performance.md §1), p50/p99/max and each stage's share.
#pragma once

namespace teleop::bench {

// Runs a slave and a master teleopd (emulated hand and Falcon, the scripted Exp. 2 operator on
// the tennis ball) for `seconds`, reads every tick of the master's telemetry and prints the
// `haptic_*_realtime` keys; false (and why, on stderr) if the pair did not run.
bool print_haptic_delay_realtime(double seconds);

}  // namespace teleop::bench
