#include "tools/station/request.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>

namespace teleop::station {

std::string path_of(std::string_view target) { return std::string(target.substr(0, target.find('?'))); }

bool same_secret(std::string_view a, std::string_view b) {
    if (a.size() != b.size()) return false;
    unsigned char diff = 0;
    for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
    return diff == 0;
}

namespace {

std::string_view trim(std::string_view v) {
    while (!v.empty() && (v.front() == ' ' || v.front() == '\t')) v.remove_prefix(1);
    while (!v.empty() && (v.back() == ' ' || v.back() == '\t')) v.remove_suffix(1);
    return v;
}

// The value of cookie `name` in a Cookie header ("a=1; b=2"); false if it has none.
bool cookie_value(std::string_view header, std::string_view name, std::string_view* value) {
    while (!header.empty()) {
        const std::size_t semi = header.find(';');
        const std::string_view pair = trim(header.substr(0, semi));
        const std::size_t eq = pair.find('=');
        if (eq != std::string_view::npos && pair.substr(0, eq) == name) return *value = pair.substr(eq + 1), true;
        if (semi == std::string_view::npos) break;
        header.remove_prefix(semi + 1);
    }
    return false;
}

}  // namespace

bool token_ok(std::string_view target, std::string_view authorization, std::string_view cookie, const std::string& token) {
    if (token.empty()) return true;
    const std::size_t q = target.find("token=");
    if (q != std::string_view::npos && (q == 0 || target[q - 1] == '?' || target[q - 1] == '&')) {
        const std::size_t amp = target.find('&', q);
        if (same_secret(target.substr(q + 6, amp == std::string_view::npos ? std::string_view::npos : amp - q - 6), token)) return true;
    }
    constexpr std::string_view kBearer = "Bearer ";
    if (authorization.substr(0, kBearer.size()) == kBearer && same_secret(authorization.substr(kBearer.size()), token)) return true;
    std::string_view c;
    return cookie_value(cookie, "station_token", &c) && same_secret(c, token);
}

bool host_ok(std::string_view host, bool token_set) {
    if (token_set) return true;
    std::string_view name = host;
    if (!name.empty() && name.front() == '[') {  // [v6]:port
        const std::size_t close = name.find(']');
        if (close == std::string_view::npos) return false;
        name = name.substr(0, close + 1);
    } else if (const std::size_t colon = name.rfind(':'); colon != std::string_view::npos) {
        name = name.substr(0, colon);
    }
    if (name == "localhost" || name == "[::1]") return true;
    // a dotted quad in 127/8, parsed: a name like "127.0.0.1.example.org" is a DNS name
    in_addr a{};
    const std::string n(name);
    return inet_pton(AF_INET, n.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 24) == 127;
}

bool origin_ok(std::string_view origin, std::string_view host, const std::vector<std::string>& allowed) {
    if (origin.empty()) return true;
    constexpr std::string_view kHttp = "http://";
    if (origin.substr(0, kHttp.size()) == kHttp && origin.substr(kHttp.size()) == host && !host.empty()) return true;
    for (const std::string& a : allowed)
        if (origin == a) return true;
    return false;
}

std::string foreign_page(std::string_view host, std::string_view origin, bool token_set, const std::vector<std::string>& allowed) {
    if (!host_ok(host, token_set))
        return "Host '" + std::string(host) + "' is not a loopback name: open the station as http://127.0.0.1:PORT/ (a page under another name may be a DNS-rebinding attack; a station for other hosts needs --allow-remote and --token)";
    if (!origin_ok(origin, host, allowed))
        return "Origin '" + std::string(origin) + "' is another site: its page may not use this station (allow it with --allow-origin " + std::string(origin) + ")";
    return "";
}

std::string json_text(const nlohmann::json& j, int indent) { return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace); }

}  // namespace teleop::station
