#include "tools/station/request.hpp"

namespace teleop::station {

std::string path_of(std::string_view target) { return std::string(target.substr(0, target.find('?'))); }

bool token_ok(std::string_view target, std::string_view authorization, std::string_view cookie, const std::string& token) {
    if (token.empty()) return true;
    const std::size_t q = target.find("token=");
    if (q != std::string_view::npos && (q == 0 || target[q - 1] == '?' || target[q - 1] == '&')) {
        const std::size_t amp = target.find('&', q);
        if (target.substr(q + 6, amp == std::string_view::npos ? std::string_view::npos : amp - q - 6) == token) return true;
    }
    if (authorization == "Bearer " + token) return true;
    return cookie.find("station_token=" + token) != std::string_view::npos;
}

std::string json_text(const nlohmann::json& j, int indent) { return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace); }

}  // namespace teleop::station
