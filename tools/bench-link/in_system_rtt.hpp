// bench-link's §2 figure (issue 16): the link's round trip as the running system measures it
// (the endpoint's timestamped RTT, docs/protocol.md), a master and a slave endpoint each on its
// own thread at 1 kHz over loopback UDP, as the two boxes' link loops run them.
#pragma once

#include <string>
#include <vector>

#include "ipc/link/auth.hpp"

namespace teleop::bench {

// `cycles` ticks of both loops; every new RTT sample of the master's endpoint, µs. false with
// *error when the sockets do not open or the session does not come up.
bool in_system_rtt(const link::Key& key, int cycles, std::vector<double>* master_us, std::string* error);

}  // namespace teleop::bench
