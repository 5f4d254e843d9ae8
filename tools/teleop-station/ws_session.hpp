// One WebSocket client of the station (Boost.Beast, on the server's one thread): the page's JSON
// frames, or Foxglove's protocol when the client offers foxglove.websocket.v1
// (tools/station/foxglove.hpp). http_server.cpp hands it an accepted upgrade request.
#pragma once

// GCC 12 flags Asio's own scheduler (scheduler.ipp, inlined here) with -Wnull-dereference; the
// warning is about Boost's code, not ours, and cannot be silenced around the include alone.
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/http.hpp>

#include "tools/station/station.hpp"

namespace teleop::station {

// Takes the socket of an upgrade to /ws (already authorised and within the client limit).
void start_ws_session(boost::asio::ip::tcp::socket&& socket, Station& station,
                      boost::beast::http::request<boost::beast::http::string_body> req);

}  // namespace teleop::station
