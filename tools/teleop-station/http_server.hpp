// HTTP and WebSocket for the station (Boost.Beast over Asio, one thread): accepts connections,
// parses requests with Beast's parser (bounded header and body), checks the token, hands requests
// to the Station and upgrades "/ws" to a WebSocket that receives a frame per sampling tick.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tools/station/station.hpp"

namespace teleop::station {

struct ServerOptions {
    std::string address = "127.0.0.1";
    std::uint16_t port = 8080;  // 0: the kernel picks one (printed at start)
    std::string token;          // "" : none needed (loopback only)
    std::vector<std::string> allowed_origins;  // --allow-origin: other sites' pages that may use it
};

// Runs until SIGINT/SIGTERM; returns the exit code. Prints "teleop-station: listening on
// http://ADDR:PORT/" once the socket is bound (tests wait for that line).
int serve(Station& station, const ServerOptions& o);

}  // namespace teleop::station
