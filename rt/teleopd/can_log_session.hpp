// One CAN log per session (docs/deploy.md step 5), with can.log_sessions = N > 0: can.log_file
// "DIR/can.log" names the series; each teleopd run writes "DIR/can-YYYYMMDDTHHMMSSZ-PID.log" (its
// start in UTC, sortable, and its pid), rotated at can.log_max_mb by the writer, and before it
// starts removes the oldest of the series so that N sessions' logs remain, this one included. A
// restart never appends to or truncates a previous session's log.
#pragma once

#include <ctime>
#include <string>
#include <sys/types.h>

namespace teleop::teleopd {

std::string session_log_path(const std::string& configured, std::time_t start, pid_t pid);

// Removes the oldest logs of the series (and their .1 parts) so that keep - 1 remain for the new
// one to join; returns how many it removed, *note says which (or "" for none).
int prune_session_logs(const std::string& configured, unsigned keep, std::string* note);

}  // namespace teleop::teleopd
