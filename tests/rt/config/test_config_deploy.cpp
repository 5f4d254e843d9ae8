// tools/deploy/ stays consistent with the configs it installs: each unit grants the real-time
// limits its box's config asks for (LimitRTPRIO >= every loop priority, unlimited memlock, the two
// capabilities and no more), the CAN set-up is 1 Mbit/s with automatic bus-off restart, the udev
// rule matches the Falcon, and the shell script parses.
#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "rt/config/config.hpp"
// cmocka.h defines fail() as a macro: include it after the standard headers.
#include "tests/support/cmocka.hpp"

using namespace teleop::config;

namespace {

std::string slurp(const std::string& path) {
    std::ifstream in(path);
    if (!in) fail_msg("cannot read %s", path.c_str());
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// Value of "Key=" in a unit file (first occurrence at the start of a line), "" if absent.
std::string unit_value(const std::string& unit, const std::string& key) {
    std::istringstream in(unit);
    std::string line;
    while (std::getline(in, line))
        if (line.rfind(key + "=", 0) == 0) return line.substr(key.size() + 1);
    return "";
}

void check_unit(const char* unit_path, const char* config_path, Role role) {
    const std::string unit = slurp(unit_path);
    TeleopConfig c;
    std::string err;
    if (!load_config(config_path, &c, &err)) fail_msg("%s: %s", config_path, err.c_str());
    assert_int_equal(c.role, role);
    const int max_prio = std::max({c.rt.io.priority, c.rt.link.priority, c.rt.estimator.priority, c.rt.telemetry.priority});
    const std::string rtprio = unit_value(unit, "LimitRTPRIO");
    assert_false(rtprio.empty());
    if (std::atoi(rtprio.c_str()) < max_prio)
        fail_msg("%s: LimitRTPRIO=%s below the priority %d that %s asks for", unit_path, rtprio.c_str(), max_prio, config_path);
    assert_string_equal(unit_value(unit, "LimitMEMLOCK").c_str(), "infinity");
    assert_string_equal(unit_value(unit, "AmbientCapabilities").c_str(), "CAP_SYS_NICE CAP_IPC_LOCK");
    assert_string_equal(unit_value(unit, "CapabilityBoundingSet").c_str(), "CAP_SYS_NICE CAP_IPC_LOCK");
    assert_true(unit.find("CAP_NET_ADMIN\n") == std::string::npos);
    assert_false(unit_value(unit, "User").empty());
    assert_string_equal(unit_value(unit, "Restart").c_str(), "on-failure");
    assert_false(unit_value(unit, "CPUAffinity").empty());
    // Both the pre-flight and the daemon read the installed copy of this config.
    const std::string installed = std::string("/etc/teleop/") + (role == Role::kMaster ? "master" : "slave") + ".toml";
    assert_true(unit_value(unit, "ExecStartPre").find("--check --config " + installed) != std::string::npos);
    assert_true(unit_value(unit, "ExecStart").find("--config " + installed) != std::string::npos);
    assert_true(c.link.key_file == "/etc/teleop/link.key");
}

}  // namespace

static void master_unit_matches_master_config(void**) {
    check_unit("tools/deploy/teleopd-master.service", "tools/deploy/master.toml", Role::kMaster);
}

static void slave_unit_matches_slave_config(void**) {
    check_unit("tools/deploy/teleopd-slave@.service", "tools/deploy/slave.toml", Role::kSlave);
    const std::string unit = slurp("tools/deploy/teleopd-slave@.service");
    TeleopConfig c;
    std::string err;
    assert_true(load_config("tools/deploy/slave.toml", &c, &err));
    // The unit is instantiated with the CAN interface the config names: it waits for that
    // interface's set-up and hands the name to the pre-flight, which compares.
    assert_true(unit.find("Requires=teleop-can@%i.service") != std::string::npos);
    assert_true(unit.find("After=teleop-can@%i.service") != std::string::npos);
    assert_true(unit.find("Environment=TELEOP_UNIT_CAN_INTERFACE=%i") != std::string::npos);
    assert_true(unit.find("enable --now teleopd-slave@" + c.hand.can_interface + "\n") != std::string::npos);
}

static void can_setup_is_1mbit_with_restart(void**) {
    const std::string s = slurp("tools/deploy/teleop-can-setup");
    assert_true(s.find("BITRATE=${2:-1000000}") != std::string::npos);
    assert_true(s.find("type can bitrate \"$BITRATE\" restart-ms 100") != std::string::npos);
    assert_int_equal(std::system("sh -n tools/deploy/teleop-can-setup"), 0);
    const std::string unit = slurp("tools/deploy/teleop-can@.service");
    assert_true(unit_value(unit, "ExecStart").find("teleop-can-setup %i") != std::string::npos);
}

static void udev_rule_matches_the_falcon(void**) {
    const std::string r = slurp("tools/deploy/99-novint-falcon.rules");
    assert_true(r.find("ATTRS{idVendor}==\"0403\", ATTRS{idProduct}==\"cb48\"") != std::string::npos);
    assert_true(r.find("GROUP=\"teleop\"") != std::string::npos);
    assert_true(r.find("MODE=\"0660\"") != std::string::npos);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(master_unit_matches_master_config),
        cmocka_unit_test(slave_unit_matches_slave_config),
        cmocka_unit_test(can_setup_is_1mbit_with_restart),
        cmocka_unit_test(udev_rule_matches_the_falcon),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
