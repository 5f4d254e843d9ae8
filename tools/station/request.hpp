// What the server takes from a request before the routes see it, without Boost.Beast (so the fuzz
// target and the tests reach it): the path of a request target and the token check; and how every
// answer is written as JSON text.
#pragma once

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace teleop::station {

// "/api/state?token=x" -> "/api/state".
std::string path_of(std::string_view target);

// The token from the target's query ("?token=T", "&token=T"), "Authorization: Bearer T", or the
// cookie the pages set ("station_token=T"); an empty token needs nothing.
bool token_ok(std::string_view target, std::string_view authorization, std::string_view cookie, const std::string& token);

// JSON as text, never throwing: a request's path may hold bytes that are not UTF-8 (Beast's
// parser lets 0x80..0xFF through), echoed in an error; nlohmann's dump() throws on them, which
// would end the station. They are written as U+FFFD. Every answer and message goes through here.
std::string json_text(const nlohmann::json& j, int indent = -1);

}  // namespace teleop::station
