// teleopd at start-up: bad configs of every kind get their specific message and exit code, --check
// reports every line, and a FIFO as its config or key, or an unwritable --results, is refused
// before anything starts.
#include <cstring>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "tests/system/teleopd_run.hpp"
#include "tests/support/ports.hpp"
#include "tests/support/wait.hpp"

using namespace teleop;
using namespace sys_test;

static void bad_configs_exit_2_with_their_message(void**) {
    Scratch s;
    std::string out;
    assert_int_equal(run_teleopd(s, {"--config", s.dir + "/missing.toml"}, &out), teleopd::kConfig);
    assert_non_null(strstr(out.c_str(), "cannot read config"));
    expect_config_error(s, "role = \"slave\"\n[devices\n", "TOML syntax error");
    expect_config_error(s, std::string(kGood) + "[link2]\nx = 1\n", "unknown table 'link2'");
    expect_config_error(s, std::string(kGood) + "[control.force]\nk_ff = 0.7\n", "unknown key 'control.force.k_ff' (did you mean 'control.force.k_f'?)");
    expect_config_error(s, "role = \"slave\"\n[devices]\nhand = \"emulated\"\n[link]\npeer = \"127.0.0.1\"\n", "key 'link.key_file'");
    expect_config_error(s, std::string(kGood) + "[control.force]\ngrasp_cap_n = \"seven\"\n", "bad.toml:8: key 'control.force.grasp_cap_n'");
    expect_config_error(s, "role = \"slave\"\n[devices]\nhand = \"socketcan:\"\n[link]\npeer = \"127.0.0.1\"\nkey_file = \"link.key\"\n",
                        "key 'devices.hand': needs an interface name");
    expect_config_error(s, std::string(kGood) + "lost_after = 0\n", "bad.toml:7: key 'link.lost_after': 0 is outside [1, 1000]");
    expect_config_error(s, std::string(kGood) + "bind_port = 0\n", "bad.toml:7: key 'link.bind_port': 0 is outside [1, 65535]");
    // the master config that passed --check and drove a finger to 14.7 N: refused by both
    const std::string gains = "role = \"master\"\n[devices]\nfalcon = \"emulated\"\n[link]\npeer = \"127.0.0.1\"\nkey_file = \"link.key\"\n"
                              "[control.mapping]\nalpha_deg_per_m = 1000\nkp_max_deg_per_m = 1e6\n";
    for (bool check : {false, true}) {
        expect_config_error(s, gains, "bad.toml:8: key 'control.mapping.alpha_deg_per_m': 1000 is outside [0, 10]", check);
        expect_config_error(s, gains, "bad.toml:9: key 'control.mapping.kp_max_deg_per_m': 1e6 is outside [10, 5000]", check);
    }
    // the emulated world's objects: a name the objects file lacks, no objects file (both found when
    // the world is built, after the real-time checks), a name that is no id (found by the parser)
    const std::string objects_file = "objects_file = \"" + teleop::test::objects_file() + "\"\n";
    const std::string best_effort = "[rt]\npolicy = \"best_effort\"\n";
    expect_config_error(s, std::string(kGood) + best_effort + "[emulation]\nobjects = [\"rubber-duck\"]\n" + objects_file,
                        "bad.toml: key 'emulation.objects': names an unknown object \"rubber-duck\"; " +
                            teleop::test::objects_file() + " has: plush-doll, ocean-ball, tennis-ball, toy-egg, water-bottle");
    expect_config_error(s, std::string(kGood) + best_effort + "[emulation]\nobjects = [\"tennis-ball\"]\n",
                        "cannot read object file " + s.dir + "/objects.toml");
    expect_config_error(s, std::string(kGood) + "[emulation]\nobjects = [\"tennis_ball\"]\n",
                        "bad.toml:8: key 'emulation.objects': must be an array of 1 to 128 object names, kebab-case ids");
    expect_config_error(s, std::string(kGood) + "[rt]\nio = { priority = 120 }\n", "key 'rt.io.priority'");
    // a config that parses but names a key file that is not one: the link, exit 5
    const std::string p = s.write("nokey.toml", std::string("role = \"slave\"\n[devices]\nhand = \"emulated\"\n[link]\npeer = \"127.0.0.1\"\nkey_file = \"nokey\"\n[rt]\npolicy = \"best_effort\"\n") +
                                              "[emulation]\n" + objects_file);
    assert_int_equal(run_teleopd(s, {"--config", p}, &out), teleopd::kLink);
    assert_non_null(strstr(out.c_str(), "nokey"));
    // an all-zero key: refused at start (the link, exit 5) and by --check, naming the file
    const std::string zero = s.dir + "/zero.key";
    std::ofstream(zero) << std::string(32, '\0');
    chmod(zero.c_str(), 0600);
    const std::string z = s.write("zero.toml", "role = \"slave\"\n[devices]\nhand = \"emulated\"\n[link]\npeer = \"127.0.0.1\"\nkey_file = \"zero.key\"\n[rt]\npolicy = \"best_effort\"\n[emulation]\n" + objects_file);
    const std::string zero_msg = "key file " + zero + ": all 32 bytes are zero";
    assert_int_equal(run_teleopd(s, {"--config", z}, &out), teleopd::kLink);
    if (out.find(zero_msg) == std::string::npos) fail_msg("start with an all-zero key:\n%s", out.c_str());
    assert_int_equal(run_teleopd(s, {"--check", "--config", z}, &out), teleopd::kCheckFailed);
    if (out.find(zero_msg) == std::string::npos) fail_msg("--check with an all-zero key:\n%s", out.c_str());
    // and the command line
    assert_int_equal(run_teleopd(s, {"--bogus"}, &out), teleopd::kUsage);
    // enforce on a kernel without PREEMPT_RT (this machine): refused, exit 3, saying what is missing
    const std::string e = s.write("enforce.toml", std::string(kGood) + "[rt]\npolicy = \"enforce\"\n");
    const int code = run_teleopd(s, {"--config", e}, &out);
    std::ifstream rt_flag("/sys/kernel/realtime");
    int realtime = 0;
    if (!(rt_flag >> realtime) || realtime != 1) {  // on a PREEMPT_RT kernel enforce may well start
        assert_int_equal(code, teleopd::kRealtime);
        assert_non_null(strstr(out.c_str(), "PREEMPT_RT"));
    }
}

static void preflight_reports_every_line(void**) {
    Scratch s;
    const std::string p = s.write("slave.toml", std::string(kGood) + "[rt]\npolicy = \"best_effort\"\n");
    std::string out;
    const int code = run_teleopd(s, {"--check", "--config", p}, &out);
    std::printf("%s", out.c_str());
    for (const char* line : {"PREEMPT_RT", "RLIMIT_RTPRIO", "RLIMIT_MEMLOCK", "rt.io.cpu", "cpu_dma_latency",
                             "link.key_file", "hand"})
        assert_non_null(strstr(out.c_str(), line));
    assert_true(code == teleopd::kOk || code == teleopd::kCheckFailed);
    // enforce on this kernel (no PREEMPT_RT here): the pre-flight says what to fix
    const std::string q = s.write("enforce.toml", std::string(kGood) + "[rt]\npolicy = \"enforce\"\n");
    if (run_teleopd(s, {"--check", "--config", q}, &out) == teleopd::kCheckFailed)
        assert_non_null(strstr(out.c_str(), "FIX"));
}

// A FIFO as the config or as the key file is refused at once (open() used to block for ever, with
// SIGTERM blocked), and so is an unusable --results, before anything starts.
static void special_files_are_refused_at_start(void**) {
    Scratch s;
    std::string out;
    const std::string fifo_cfg = s.dir + "/fifo.toml";
    assert_int_equal(mkfifo(fifo_cfg.c_str(), 0600), 0);
    assert_int_equal(run_teleopd(s, {"--config", fifo_cfg}, &out, 10), teleopd::kConfig);
    assert_non_null(strstr(out.c_str(), "fifo.toml: not a regular file"));

    assert_int_equal(mkfifo((s.dir + "/fifo.key").c_str(), 0600), 0);
    const std::string seg = "fifo-" + std::to_string(getpid());
    std::string t = sys_test::box_config("slave", "127.0.0.1", 47970, "127.0.0.1", 47971, seg, "");
    t.replace(t.find("link.key"), 8, "fifo.key");
    const std::string cfg = s.write("fifokey.toml", t);
    assert_int_equal(run_teleopd(s, {"--config", cfg, "--duration", "5"}, &out, 10), teleopd::kLink);
    assert_non_null(strstr(out.c_str(), "fifo.key: not a regular file"));

    const std::string good = lone_slave(s, "slave.toml", 47980, "res-" + std::to_string(getpid()));
    for (const std::string& bad : {s.dir + "/no-such-dir/trials.csv", s.dir, fifo_cfg}) {
        assert_int_equal(run_teleopd(s, {"--config", good, "--duration", "5", "--results", bad}, &out, 10),
                         teleopd::kUsage);
        assert_non_null(strstr(out.c_str(), ("--results " + bad + ": ").c_str()));
        assert_null(strstr(out.c_str(), "running"));  // refused before start-up
    }
}

TELEOPD_SUITE_MAIN(
    cmocka_unit_test(bad_configs_exit_2_with_their_message),
    cmocka_unit_test(preflight_reports_every_line),
    cmocka_unit_test(special_files_are_refused_at_start))
