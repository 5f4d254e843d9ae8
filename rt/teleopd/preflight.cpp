#include "rt/teleopd/preflight.hpp"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include <toml++/toml.h>

#include "rt/teleopd/preflight_report.hpp"

namespace teleop::teleopd {

PreflightReport::PreflightReport(const config::TeleopConfig& cfg, bool as_unit)
    : cfg_(cfg), strict_(cfg.rt.policy == config::RtPolicy::kEnforce), as_unit_(as_unit) {}

std::string unit_path(const config::TeleopConfig& cfg) {
    const char* dir = std::getenv("TELEOP_UNIT_DIR");  // a staged install (tests/deploy)
    // The slave's is the template teleopd-slave@.service, instantiated with the CAN interface.
    return std::string(dir ? dir : "/etc/systemd/system") +
           (cfg.role == config::Role::kMaster ? "/teleopd-master.service" : "/teleopd-slave@.service");
}

std::string unit_setting(const config::TeleopConfig& cfg, const std::string& key) {
    std::ifstream in(unit_path(cfg));
    std::string value;
    for (std::string l; std::getline(in, l);)
        if (l.rfind(key + "=", 0) == 0) value = l.substr(key.size() + 1);  // the last one counts, as for systemd
    return value;
}

std::string PreflightReport::where(const char* key) const {
    if (key == nullptr || *key == '\0') return cfg_.source;
    try {
        const toml::table t = toml::parse_file(cfg_.source);  // loaded already: it parses
        if (const toml::node_view<const toml::node> n = t.at_path(key); n)
            return cfg_.source + ":" + std::to_string(n.node()->source().begin.line) + " " + key;
    } catch (const toml::parse_error&) {
    }
    return cfg_.source + " " + key + " (default)";
}

void PreflightReport::print(const char* mark, const std::string& what, const std::string& text, const char* key) const {
    std::printf("%-4s %-22s %s  [%s]\n", mark, what.c_str(), text.c_str(), where(key).c_str());
}

void PreflightReport::line(bool ok, const std::string& what, const std::string& text, const char* key) {
    print(ok ? "ok" : "FIX", what, text, key);
    if (!ok) ++bad_;
}

void PreflightReport::soft(bool ok, const std::string& what, const std::string& text, const char* key) {
    if (ok || strict_) return line(ok, what, text, key);
    print("warn", what, text, key);
}

void PreflightReport::warn(const std::string& what, const std::string& text, const char* key) { print("warn", what, text, key); }

int preflight(const config::TeleopConfig& cfg, bool as_unit) {
    PreflightReport r(cfg, as_unit);
    if (as_unit) std::printf("as the unit runs it: %s (User=%s)\n", unit_path(cfg).c_str(), unit_setting(cfg, "User").c_str());
    r.line(true, "config", std::string("role ") + config::to_string(cfg.role) + ", rt.policy " + config::to_string(cfg.rt.policy),
           "role");
    check_files(r);
    check_environment(r);
    check_devices(r);
    std::printf("%s\n", r.bad() == 0 ? "pre-flight: ok" : "pre-flight: fix the lines marked FIX");
    return r.bad();
}

}  // namespace teleop::teleopd
