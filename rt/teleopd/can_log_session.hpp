// One CAN log per session (docs/deploy.md step 5), with can.log_sessions = N > 0: can.log_file
// "DIR/can.log" names the series; each teleopd run writes "DIR/can-NNNNNN-YYYYMMDDTHHMMSSZ-PID.log":
// its session number in the series (one more than the highest there, so the names sort in the
// order the sessions started even if the wall clock was stepped back or two started in the same
// second), its start in UTC and its pid. The writer rotates it at can.log_max_mb; before it starts,
// teleopd removes the oldest of the series so that N sessions' logs remain, this one included. A
// restart never appends to or truncates a previous session's log. (The link's session id is not
// known yet when the log opens, before the handshake: the journal's "link up" line has it.)
#pragma once

#include <ctime>
#include <string>
#include <sys/types.h>

namespace teleop::teleopd {

// The number the next session of the series gets: 1 + the highest in DIR (1 for none).
unsigned long next_session_number(const std::string& configured);
std::string session_log_path(const std::string& configured, unsigned long number, std::time_t start, pid_t pid);

// Removes the oldest logs of the series (and their .1 parts) so that keep - 1 remain for the new
// one to join; returns how many it removed, *note says which (or "" for none). Logs named by an
// older teleopd (STEM-YYYYMMDDTHHMMSSZ-PID.EXT, no number) count as older than any numbered one.
int prune_session_logs(const std::string& configured, unsigned keep, std::string* note);

}  // namespace teleop::teleopd
