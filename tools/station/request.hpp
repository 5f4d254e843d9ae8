// What the server takes from a request before the routes see it, without Boost.Beast (so the fuzz
// target and the tests reach it): the path of a request target and the token check; and how every
// answer is written as JSON text.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace teleop::station {

// "/api/state?token=x" -> "/api/state".
std::string path_of(std::string_view target);

// The token from the target's query ("?token=T", "&token=T"), "Authorization: Bearer T", or the
// cookie the pages set (a pair "station_token=T" of the Cookie header, exactly); an empty token
// needs nothing. Compared in constant time.
bool token_ok(std::string_view target, std::string_view authorization, std::string_view cookie, const std::string& token);

// A browser is a confused deputy: any page it shows may aim requests at 127.0.0.1 (docs/security.md).
// Without a token (loopback only) the request's Host must be a loopback name — 127.x.y.z,
// localhost, [::1], with or without a port — so a page whose name was rebound to 127.0.0.1 (DNS
// rebinding) is refused; with a token the token decides (a rebinding page has neither it nor the
// SameSite cookie).
bool host_ok(std::string_view host, bool token_set);
// The Origin a browser sends with every WebSocket handshake and cross-site or POST request: absent
// (curl, the project's tools), the station's own ("http://" + Host), or one the operator allowed
// (--allow-origin, e.g. Foxglove Studio's page). Anything else is another site's page.
bool origin_ok(std::string_view origin, std::string_view host, const std::vector<std::string>& allowed);
// Both checks: "" when neither refuses, else the refusal's message (answered 403).
std::string foreign_page(std::string_view host, std::string_view origin, bool token_set, const std::vector<std::string>& allowed);
// Equal, in a time that depends only on the lengths.
bool same_secret(std::string_view a, std::string_view b);

// JSON as text, never throwing: a request's path may hold bytes that are not UTF-8 (Beast's
// parser lets 0x80..0xFF through), echoed in an error; nlohmann's dump() throws on them, which
// would end the station. They are written as U+FFFD. Every answer and message goes through here.
std::string json_text(const nlohmann::json& j, int indent = -1);

}  // namespace teleop::station
