// Start-up of one side of the link from the config, shared by both boxes: key file, peer and bind
// addresses, the UDP socket (unless a test hands in another datagram seam), the endpoint.
#pragma once

#include <memory>
#include <string>

#include "ipc/link/endpoint.hpp"
#include "ipc/link/udp.hpp"
#include "rt/config/config.hpp"

namespace teleop::app {

struct LinkParts {
    std::unique_ptr<link::UdpDatagram> udp;  // null when `datagram` was given
    std::unique_ptr<link::Endpoint> endpoint;
};

// nonce_seed 0: nonces from the system RNG (the rig); otherwise deterministic (lockstep tests).
bool make_link(const config::TeleopConfig& cfg, link::Datagram* datagram, std::uint64_t nonce_seed,
               LinkParts* out, std::string* error);

}  // namespace teleop::app
