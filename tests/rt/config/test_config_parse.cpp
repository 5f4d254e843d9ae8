// teleopd's TOML configuration: good configs, and bad configs of every kind with their messages.
#include <cmath>
#include <string>

#include "rt/config/config.hpp"
// cmocka.h defines fail() as a macro: include it after the standard headers.
#include "tests/support/cmocka.hpp"

using namespace teleop::config;

namespace {

const char* kMinimalMaster = R"(role = "master"
[devices]
falcon = "emulated"
[link]
peer = "127.0.0.1"
peer_port = 47801
bind_port = 47800
key_file = "/etc/teleop/link.key"
)";

std::string parse_error(const std::string& text) {
    TeleopConfig c;
    std::string err;
    if (parse_config(text, "teleop.toml", &c, &err)) fail_msg("config unexpectedly accepted:\n%s", text.c_str());
    return err;
}

void expect_error(const std::string& text, const char* want) {
    const std::string err = parse_error(text);
    if (err.find(want) == std::string::npos) fail_msg("error:\n%s\ndoes not contain:\n%s", err.c_str(), want);
}

}  // namespace

static void minimal_master_gets_defaults(void**) {
    TeleopConfig c;
    std::string err;
    assert_true(parse_config(kMinimalMaster, "teleop.toml", &c, &err));
    assert_int_equal(c.role, Role::kMaster);
    assert_true(c.falcon.emulated);
    assert_string_equal(c.link.peer.c_str(), "127.0.0.1");
    assert_int_equal(c.link.peer_port, 47801);
    assert_int_equal(c.link.lost_after, 20);
    assert_int_equal(c.link.replay_window, 64);
    assert_string_equal(c.telemetry_name.c_str(), "master");  // segment /dev/shm/teleop-master
    assert_int_equal(c.rt.policy, RtPolicy::kEnforce);
    assert_int_equal(c.mapping, Mapping::kVariable);
    // The paper's defaults, and their one conversion to SI (control/config.hpp).
    const auto& m = c.control.mapping;
    assert_true(m.kp_constant_deg_per_m == 400.0);
    assert_true(std::fabs(m.kp_constant() - 400.0 * M_PI / 180.0) < 1e-12);
    assert_true(m.alpha_deg_per_m == 1.5);
    assert_true(c.control.force.k_f == 0.7);
    assert_true(c.control.force.finger_force_clamp_n == 15.0);
    assert_true(c.control.force.grasp_cap_n == 7.0);
    assert_true(c.control.force.precontact_cap_n == 2.0);
    assert_true(c.control.estimator.forgetting == 1.0);
    assert_int_equal(c.control.estimator.update_period_ticks, 10);
}

static void every_section_is_read(void**) {
    const std::string text = R"(role = "slave"
[devices]
hand = "socketcan:can1"
falcon = "usb:2"
[link]
peer = "10.0.0.1"
bind = "10.0.0.2"
key_file = "keys/link.key"
lost_after = 5
replay_window = 128
hello_every = 3
force_ramp_s = 0.25
[rt]
policy = "best_effort"
lock_memory = false
io = { priority = 95, cpu = 1 }
link.priority = 85
link.cpu = 2
[rt.telemetry]
priority = 0
cpu = -1
[telemetry]
name = "rig-slave"
[can]
log_file = "/var/log/teleop/can.log"
[control.mapping]
mode = "constant"
kp_constant_deg_per_m = 300
kp_min_deg_per_m = 50.5
[control.contact]
on_torque = 0.05
off_torque = 0.03
[control.estimator]
exponent_mode = "fixed"
measure = "hc_k"
p0 = 1e3
)";
    TeleopConfig c;
    std::string err;
    if (!parse_config(text, "/etc/teleop/slave.toml", &c, &err)) fail_msg("%s", err.c_str());
    assert_int_equal(c.role, Role::kSlave);
    assert_false(c.hand.emulated);
    assert_string_equal(c.hand.can_interface.c_str(), "can1");
    assert_false(c.falcon.emulated);
    assert_int_equal(c.falcon.usb_index, 2);
    assert_string_equal(c.link.key_file.c_str(), "/etc/teleop/keys/link.key");  // relative to the file
    assert_int_equal(c.link.lost_after, 5);
    assert_int_equal(c.link.replay_window, 128);
    assert_int_equal(c.link.hello_every, 3);
    assert_true(c.link.force_ramp_s == 0.25);
    assert_int_equal(c.rt.policy, RtPolicy::kBestEffort);
    assert_false(c.rt.lock_memory);
    assert_int_equal(c.rt.io.priority, 95);
    assert_int_equal(c.rt.io.cpu, 1);
    assert_int_equal(c.rt.link.priority, 85);
    assert_int_equal(c.rt.telemetry.cpu, -1);
    assert_string_equal(c.telemetry_name.c_str(), "rig-slave");
    assert_string_equal(c.can_log_file.c_str(), "/var/log/teleop/can.log");
    assert_int_equal(c.mapping, Mapping::kConstant);
    assert_true(c.control.mapping.kp_constant_deg_per_m == 300.0);  // integer accepted for a number
    assert_true(c.control.mapping.kp_min_deg_per_m == 50.5);
    assert_true(c.control.contact.off_torque == 0.03);
    assert_int_equal(c.control.estimator.exponent_mode, teleop::control::ExponentMode::fixed);
    assert_int_equal(c.control.estimator.measure, teleop::control::StiffnessMeasure::hc_k);
    assert_true(c.control.estimator.p0 == 1e3);
}

static void syntax_errors_have_line_and_column(void**) {
    expect_error("role = \"master\"\n[link\npeer = 1\n", "teleop.toml:2:");
    expect_error("role = \"master\"\n[link\npeer = 1\n", "TOML syntax error");
    expect_error("role = master\n", "teleop.toml:1:");
    expect_error(std::string(kMinimalMaster) + "[link]\n", "TOML syntax error");  // table defined twice
}

static void unknown_keys_are_errors(void**) {
    expect_error(std::string(kMinimalMaster) + "lost_aftr = 3\n",
                 "teleop.toml:9: unknown key 'link.lost_aftr' (did you mean 'link.lost_after'?)");
    expect_error(std::string(kMinimalMaster) + "[linc]\npeer = \"1.2.3.4\"\n", "unknown table 'linc' (did you mean 'link'?)");
    expect_error(std::string(kMinimalMaster) + "[rt.io]\npriority = 90\nnice = 3\n", "teleop.toml:11: unknown key 'rt.io.nice'");
    expect_error("colour = \"blue\"\n" + std::string(kMinimalMaster), "teleop.toml:1: unknown key 'colour'");
}

static void wrong_types_and_ranges(void**) {
    const std::string m = kMinimalMaster;
    expect_error(m + "lost_after = -3\n", "teleop.toml:9: key 'link.lost_after': -3 is outside [1, 1000]");
    expect_error(m + "lost_after = \"20\"\n", "key 'link.lost_after': must be an integer in [1, 1000], got \"20\" (a string)");
    expect_error(m + "lost_after = 2.5\n", "key 'link.lost_after': must be an integer in [1, 1000], got 2.5");
    expect_error(m + "replay_window = 4096\n", "key 'link.replay_window': 4096 is outside [1, 1024]");
    expect_error(m + "force_ramp_s = nan\n", "key 'link.force_ramp_s': must be a finite number, got nan");
    expect_error(m + "force_ramp_s = 0\n", "key 'link.force_ramp_s': 0 is outside [0.001, 1]");
    std::string port = m;
    port.replace(port.find("47801"), 5, "70000");
    expect_error(port, "teleop.toml:6: key 'link.peer_port': 70000 is outside [1, 65535]");
    port.replace(port.find("70000"), 5, "0");
    expect_error(port, "key 'link.peer_port': 0 is outside [1, 65535]");
    expect_error(m + "hello_every = [1, 2]\n", "key 'link.hello_every': must be an integer in [1, 1000], got an array");
    expect_error(m + "[rt]\nlock_memory = \"yes\"\n", "teleop.toml:10: key 'rt.lock_memory': must be true or false, got \"yes\" (a string)");
    expect_error(m + "[rt]\npolicy = \"strict\"\n", "key 'rt.policy': must be one of \"enforce\", \"best_effort\", got \"strict\" (a string)");
    expect_error(m + "[rt.io]\npriority = 100\n", "key 'rt.io.priority': 100 is outside [0, 99]");
    expect_error(m + "[rt.link]\ncpu = -2\n", "key 'rt.link.cpu': -2 is outside [-1, 1023]");
    expect_error(m + "[telemetry]\nname = \"a/b\"\n", "key 'telemetry.name': must be a name of 1 to 200 letters");
    expect_error(m + "[can]\nlog_file = 3\n", "key 'can.log_file': must be a file path (a string), got 3");
    expect_error(m + "[rt]\nio = 5\n", "teleop.toml:10: key 'rt.io': must be a table ([rt.io] or { ... }), got 5");
}

static void role_devices_and_addresses(void**) {
    const std::string link = "[link]\npeer = \"10.0.0.1\"\nkey_file = \"k\"\n";
    expect_error("role = \"observer\"\n", "teleop.toml:1: key 'role': must be one of \"master\", \"slave\", got \"observer\" (a string)");
    expect_error("[devices]\nhand = \"emulated\"\n" + link, "teleop.toml: missing required key 'role'");
    expect_error("role = \"slave\"\n" + link, "teleop.toml: missing required key 'devices.hand' (needed by a slave)");
    expect_error("role = \"master\"\n" + link, "missing required key 'devices.falcon' (needed by a master)");
    expect_error("role = \"slave\"\n[devices]\nhand = \"can0\"\n" + link,
                 "teleop.toml:3: key 'devices.hand': must be \"socketcan:IFNAME\" or \"emulated\", got \"can0\" (a string)");
    expect_error("role = \"slave\"\n[devices]\nhand = \"socketcan:\"\n" + link, "needs an interface name of 1 to 15 characters");
    expect_error("role = \"slave\"\n[devices]\nhand = \"socketcan:averyveryverylongname\"\n" + link, "needs an interface name");
    expect_error("role = \"master\"\n[devices]\nfalcon = \"usb:x\"\n" + link, "key 'devices.falcon': needs a device index from 0 to 15");
    expect_error("role = \"master\"\n[devices]\nfalcon = \"usb:16\"\n" + link, "needs a device index from 0 to 15");
    expect_error("role = \"master\"\n[devices]\nfalcon = \"serial\"\n" + link, "must be \"usb\", \"usb:INDEX\" or \"emulated\"");
    expect_error("role = \"master\"\n[devices]\nfalcon = \"usb\"\n[link]\nkey_file = \"k\"\n", "missing required key 'link.peer'");
    expect_error("role = \"master\"\n[devices]\nfalcon = \"usb\"\n[link]\npeer = \"10.0.0.1\"\n", "missing required key 'link.key_file'");
    expect_error("role = \"master\"\n[devices]\nfalcon = \"usb\"\n[link]\npeer = \"10.0.0.300\"\nkey_file = \"k\"\n",
                 "teleop.toml:5: key 'link.peer': must be an IPv4 address such as \"10.0.0.2\", got \"10.0.0.300\" (a string)");
    expect_error("role = \"master\"\n[devices]\nfalcon = \"usb\"\n[link]\npeer = \"10.0.0.1\"\nkey_file = \"\"\n",
                 "key 'link.key_file': must not be empty");
    expect_error("role = \"master\"\n[devices]\nfalcon = \"usb\"\n[link]\npeer = \"127.0.0.1\"\nbind = \"127.0.0.1\"\nkey_file = \"k\"\n",
                 "key 'link.peer_port': equals link.bind_port on the same address: the box would talk to itself, got 47800");
}

static void control_ranges_and_relations(void**) {
    const std::string m = kMinimalMaster;
    expect_error(m + "[control.estimator]\nforgetting = 1.2\n",
                 "teleop.toml:10: key 'control.estimator.forgetting': 1.2 is outside (0.9, 1]");
    expect_error(m + "[control.contact]\noff_torque = 0.05\n",
                 "teleop.toml:10: key 'control.contact.off_torque': 0.05 is outside [0, 0.04) (must be < on_torque = 0.04)");
    // A default that becomes invalid because of another key: named, marked as the default.
    expect_error(m + "[control.mapping]\nkp_min_deg_per_m = 2000\n",
                 "teleop.toml: key 'control.mapping.kp_max_deg_per_m': 1200 (the default) is outside [2000, 5000]");
    expect_error(m + "[control.force]\ngrasp_cap_n = 20\n", "teleop.toml:10: key 'control.force.grasp_cap_n': 20 is outside (0, 19.6]");
    expect_error(m + "[control.mapping]\nmode = \"linear\"\n", "key 'control.mapping.mode': must be one of \"variable\", \"constant\"");
    // What only control::validate knows (a sign, not a range) still reaches the key's line.
    expect_error(m + "[control.mapping]\nclose_sign = 0.5\n", "teleop.toml:10: key 'control.mapping.close_sign': must be +1 or -1, got 0.5");
}

static void all_problems_reported_at_once(void**) {
    const std::string err = parse_error(std::string(kMinimalMaster) + "lost_after = 0\nreplay_window = 0\nbogus = 1\n");
    assert_true(err.find("teleop.toml:9: key 'link.lost_after'") != std::string::npos);
    assert_true(err.find("teleop.toml:10: key 'link.replay_window'") != std::string::npos);
    assert_true(err.find("teleop.toml:11: unknown key 'link.bogus'") != std::string::npos);
}

static void files_and_examples(void**) {
    TeleopConfig c;
    std::string err;
    assert_false(load_config("/nonexistent/teleop.toml", &c, &err));
    assert_string_equal(err.c_str(), "cannot read config /nonexistent/teleop.toml: No such file or directory");
    for (const char* f : {"tools/deploy/master.toml", "tools/deploy/slave.toml", "tools/deploy/demo-master.toml",
                          "tools/deploy/demo-slave.toml"}) {
        if (!load_config(f, &c, &err)) fail_msg("%s: %s", f, err.c_str());
    }
    assert_true(load_config("tools/deploy/slave.toml", &c, &err));
    assert_int_equal(c.role, Role::kSlave);
    assert_false(c.hand.emulated);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(minimal_master_gets_defaults),
        cmocka_unit_test(every_section_is_read),
        cmocka_unit_test(syntax_errors_have_line_and_column),
        cmocka_unit_test(unknown_keys_are_errors),
        cmocka_unit_test(wrong_types_and_ranges),
        cmocka_unit_test(role_devices_and_addresses),
        cmocka_unit_test(control_ranges_and_relations),
        cmocka_unit_test(all_problems_reported_at_once),
        cmocka_unit_test(files_and_examples),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
