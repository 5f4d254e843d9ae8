// Command line of udp-relay: every value range-checked, addresses loopback only.
#pragma once

#include <cstdint>
#include <string>

#include "ipc/link/datagram.hpp"
#include "ipc/link/memory_link.hpp"

namespace relay {

struct Options {
    std::uint16_t listen_master = 0, listen_slave = 0;  // relay ports the master / slave send to
    teleop::link::PeerAddr master, slave;                // the real ends
    std::uint64_t seed = 1;
    teleop::rt::Nanos duration = 60 * teleop::rt::kSecond;
    bool m2s = true, s2m = true;                         // which directions get the faults
    teleop::link::LinkFaults faults;
    teleop::rt::Nanos cut_start = 0, cut_len = 0;        // drop everything in this window
    std::uint64_t forge_addr_every = 0, forge_every = 0, replay_every = 0;
    std::string forge_key;
};

bool parse(int argc, char** argv, Options* o, std::string* error);
const char* usage();

}  // namespace relay
