// `teleopd --check` tells the truth about what the rig's service needs (issue 13): the Falcon's
// firmware (set, visible to the hardened unit, a valid TI boot table; accepted with its size and
// SHA-256), every line naming the config file and line of its key, the slave unit's instance
// matching devices.hand, `--as-unit` judging the files and limits as the installed unit's user
// would have them.
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <sodium.h>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

#include "tests/deploy/deploy_stage.hpp"
#include "tests/drivers/falcon/synthetic_firmware.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using deploy_test::sh;
using teleop::falcon::testing::synthetic_boot_table;

namespace {

// A scratch directory the hardened unit could see (not under /tmp: PrivateTmp hides it).
struct Dir {
    // Under /run, not the tree's build/: a checkout under /tmp, /home or /root is hidden from the
    // unit (PrivateTmp, ProtectHome), and --check rightly says so of a firmware file there.
    std::string path = "/run/teleop-deploy-check-" + std::to_string(getpid());
    Dir() {
        sh("rm -rf " + path + " && mkdir -p " + path);
        std::string err;
        teleop::link::write_key_file(path + "/link.key", &err);
    }
    ~Dir() { sh("rm -rf " + path); }
    std::string write(const std::string& name, const std::string& text) const {
        std::ofstream(path + "/" + name) << text;
        return path + "/" + name;
    }
};

// A master on a real Falcon (none is plugged in: that line says so) with `firmware`.
std::string master_config(const Dir& d, const std::string& firmware) {
    return d.write("master.toml", "role = \"master\"\n[devices]\nfalcon = \"usb\"\nfalcon_firmware = \"" + firmware +
                                      "\"\n[link]\npeer = \"127.0.0.1\"\nkey_file = \"link.key\"\n[rt]\npolicy = \"best_effort\"\n");
}

// The --check line for `what`, or "" (fails the test if the check did not run).
std::string check_line(const std::string& cfg, const std::string& what, const std::string& extra = "") {
    std::string out;
    const int rc = sh(extra + sys_test::bin("teleopd") + " --check " + "--config " + cfg, &out);
    if (rc != 0 && rc != 1) fail_msg("teleopd --check: exit %d\n%s", rc, out.c_str());
    std::printf("%s", out.c_str());
    std::istringstream in(out);
    for (std::string l; std::getline(in, l);)
        if (l.find(" " + what + " ") != std::string::npos) return l;
    return "";
}

void firmware_accepted_with_its_size_and_sha256(void**) {
    Dir d;
    const std::vector<std::uint8_t> image = synthetic_boot_table();
    std::ofstream(d.path + "/nvent_firmware.bin", std::ios::binary)
        .write(reinterpret_cast<const char*>(image.data()), static_cast<std::streamsize>(image.size()));
    std::uint8_t sha[crypto_hash_sha256_BYTES];
    crypto_hash_sha256(sha, image.data(), image.size());
    char hex[2 * sizeof sha + 1];
    sodium_bin2hex(hex, sizeof hex, sha, sizeof sha);
    const std::string l = check_line(master_config(d, "nvent_firmware.bin"), "firmware");
    assert_true(l.rfind("ok ", 0) == 0);
    assert_non_null(strstr(l.c_str(), (std::to_string(image.size()) + " bytes").c_str()));
    assert_non_null(strstr(l.c_str(), (std::string("SHA-256 ") + hex).c_str()));
    assert_non_null(strstr(l.c_str(), (d.path + "/master.toml:4 devices.falcon_firmware").c_str()));
}

void firmware_missing_invalid_or_hidden_is_a_fix(void**) {
    Dir d;
    std::string l = check_line(master_config(d, "absent.bin"), "firmware");
    assert_true(l.rfind("FIX", 0) == 0 && strstr(l.c_str(), "No such file"));
    d.write("bad.bin", std::string(64, 'x'));
    l = check_line(master_config(d, "bad.bin"), "firmware");
    assert_true(l.rfind("FIX", 0) == 0 && strstr(l.c_str(), "not a valid TI boot table"));
    l = check_line(master_config(d, "/tmp/nvent_firmware.bin"), "firmware");
    assert_true(l.rfind("FIX", 0) == 0 && strstr(l.c_str(), "hidden from the unit"));
    l = check_line(master_config(d, ""), "firmware");  // not set: works only while the firmware still runs
    assert_true(l.rfind("warn", 0) == 0 && strstr(l.c_str(), "power-cycled"));
}

void every_line_names_the_file_and_key(void**) {
    Dir d;
    const std::string cfg = master_config(d, "");
    std::string out;
    sh(sys_test::bin("teleopd") + " --check --config " + cfg, &out);
    std::istringstream in(out);
    int lines = 0;
    for (std::string l; std::getline(in, l);) {
        if (l.rfind("pre-flight:", 0) == 0) continue;
        ++lines;
        if (l.find("[" + cfg) == std::string::npos) fail_msg("line without its config file: %s", l.c_str());
    }
    assert_true(lines >= 10);
    assert_non_null(strstr(out.c_str(), (cfg + ":7 link.key_file]").c_str()));
    assert_non_null(strstr(out.c_str(), "fingerprint "));
}

// teleopd-slave@IFNAME hands its instance to the pre-flight: a devices.hand naming another
// interface is a FIX naming both (the unit set up and waits for IFNAME only).
void slave_unit_instance_must_be_the_configured_interface(void**) {
    Dir d;
    const std::string cfg = d.write("slave.toml", "role = \"slave\"\n[devices]\nhand = \"socketcan:vcan7\"\n[link]\n"
                                                  "peer = \"127.0.0.1\"\nkey_file = \"link.key\"\n[rt]\npolicy = \"best_effort\"\n");
    std::string l = check_line(cfg, "hand", "TELEOP_UNIT_CAN_INTERFACE=can1 ");
    assert_true(l.rfind("FIX", 0) == 0);
    assert_non_null(strstr(l.c_str(), "the unit is teleopd-slave@can1"));
    assert_non_null(strstr(l.c_str(), "enable teleopd-slave@vcan7"));
    assert_non_null(strstr(l.c_str(), (cfg + ":3 devices.hand]").c_str()));
    // the same instance: the interface's own checks (here: there is no vcan7)
    l = check_line(cfg, "hand", "TELEOP_UNIT_CAN_INTERFACE=vcan7 ");
    assert_null(strstr(l.c_str(), "the unit is"));
}

// As root: the files are judged for user teleop, the limits by the unit's settings.
void as_unit_judges_for_the_unit_user(void**) {
    if (geteuid() != 0 || sh("getent passwd teleop >/dev/null") != 0) skip();
    Dir d;
    ::chmod(d.path.c_str(), 0755);
    const std::string unit = d.write("teleopd-master.service",
                                     "[Service]\nUser=teleop\nLimitRTPRIO=95\nLimitMEMLOCK=infinity\n"
                                     "AmbientCapabilities=CAP_SYS_NICE CAP_IPC_LOCK\n");
    const std::string cfg = master_config(d, "");
    const std::string env = "TELEOP_UNIT_DIR=" + d.path + " ";
    // the key is root's 0600: root reads it, the service does not
    std::string l = check_line(cfg, "link.key_file", env);
    assert_true(l.rfind("ok", 0) == 0);
    l = check_line(cfg + " --as-unit", "link.key_file", env);
    assert_true(l.rfind("FIX", 0) == 0 && strstr(l.c_str(), "user teleop may not read it"));
    sh("chgrp teleop " + d.path + "/link.key " + cfg + " && chmod 0640 " + d.path + "/link.key " + cfg);
    l = check_line(cfg + " --as-unit", "link.key_file", env);
    assert_true(l.rfind("ok", 0) == 0);
    l = check_line(cfg + " --as-unit", "RLIMIT_RTPRIO", env);
    assert_true(l.rfind("ok", 0) == 0 && strstr(l.c_str(), "95 (CAP_SYS_NICE)"));
    (void)unit;
}

}  // namespace

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test(firmware_accepted_with_its_size_and_sha256),
        cmocka_unit_test(firmware_missing_invalid_or_hidden_is_a_fix),
        cmocka_unit_test(every_line_names_the_file_and_key),
        cmocka_unit_test(slave_unit_instance_must_be_the_configured_interface),
        cmocka_unit_test(as_unit_judges_for_the_unit_user),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
