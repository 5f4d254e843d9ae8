// teleop-hand-emu --check-log FILE: reads a candump -l log (the rt tier's build/rt/candump.log, a
// capture from the rig) with the project's own parser (can::parse_line) and measures the hand's
// 1 kHz schedule in it (docs/can-schedule.md): how long the driver streamed, the request rate
// (GET P to group 5 on even ticks, GET SG to group 13 on odd ones), each digit's set-point rate, the
// pucks' replies, the longest gap between requests. Fails on a line that does not parse, when the
// streaming lasted less than the minimum, or when the two-tick schedule's shape is not there.
#pragma once

#include <string>

namespace teleop::hand_emu_tool {

// Prints the figures on stdout; returns the exit status (0 ok, 1 check failed, 2 unreadable).
int check_log(const std::string& path, double min_stream_s);

}  // namespace teleop::hand_emu_tool
