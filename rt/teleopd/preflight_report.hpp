// The pre-flight's report (rt/teleopd/preflight.hpp): one line per item, "ok", "warn" or "FIX",
// what, the finding or the fix, and where in the config the item comes from ("FILE:LINE key",
// read back from the file so the operator edits the right line).
#pragma once

#include <string>

#include "rt/config/config.hpp"

namespace teleop::teleopd {

class PreflightReport {
public:
    // as_unit: judge as the installed unit would run (its user, limits, capabilities), not as this process
    PreflightReport(const config::TeleopConfig& cfg, bool as_unit);
    // FIX if !ok
    void line(bool ok, const std::string& what, const std::string& text, const char* key);
    // What enforce needs and best effort can do without: FIX under enforce, warn under best effort.
    void soft(bool ok, const std::string& what, const std::string& text, const char* key);
    void warn(const std::string& what, const std::string& text, const char* key);
    int bad() const { return bad_; }
    bool strict() const { return strict_; }
    const config::TeleopConfig& cfg() const { return cfg_; }
    bool as_unit() const { return as_unit_; }

private:
    std::string where(const char* key) const;  // "FILE:LINE key", or "FILE key (default)"
    void print(const char* mark, const std::string& what, const std::string& text, const char* key) const;

    const config::TeleopConfig& cfg_;
    bool strict_;
    bool as_unit_;
    int bad_ = 0;
};

// The environment: kernel, limits, CPUs, cpu_dma_latency (preflight_env.cpp).
void check_environment(PreflightReport& r);
// Files the unit user must read or write: config, key, firmware, CAN log (preflight_files.cpp).
void check_files(PreflightReport& r);
// The devices and the network: Falcon or CAN interface, link.bind (preflight_devices.cpp).
void check_devices(PreflightReport& r);

// The installed unit of the config's role (make install: /etc/systemd/system/teleopd-master.service,
// teleopd-slave@.service).
std::string unit_path(const config::TeleopConfig& cfg);
// One setting of its [Service] section ("" if absent or no such file).
std::string unit_setting(const config::TeleopConfig& cfg, const std::string& key);

// Whether the service may use `path` (bits: 4 read, 2 write): as this process, it opens it; with
// --as-unit as root, the modes are checked for the unit's user (teleop). "" or why not.
std::string unit_user_may(const PreflightReport& r, const std::string& path, unsigned bits = 4);

}  // namespace teleop::teleopd
