// Deployment as a new user meets it (issue 13): `make install DESTDIR=STAGE PREFIX=/usr/local`,
// the installed units pass `systemd-analyze verify`, the installed files carry the modes and group
// the service needs, and the installed teleopd pair, started as the units start it (user teleop,
// the units' ambient capabilities, limits and CPUs), runs in two network namespaces joined by a
// veth pair with emulated devices: the pre-flight passes as the unit user, both boxes connect,
// SIGTERM stops both with exit 0. Needs root (CI runs as root); without it every test is skipped.
#include <csignal>
#include <fstream>
#include <sstream>
#include <tuple>
#include <cstring>
#include <grp.h>
#include <pwd.h>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include "tests/deploy/deploy_stage.hpp"
#include "tests/support/wait.hpp"
#include "tools/common/child.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop;
using deploy_test::sh;
using deploy_test::slurp;

namespace {

deploy_test::Stage g_stage;
std::string g_setup_error;

int setup(void**) {
    if (geteuid() != 0) return 0;  // each test skips
    g_setup_error = deploy_test::ensure_unit_user();
    if (g_setup_error.empty()) g_setup_error = deploy_test::stage_install(&g_stage);
    return 0;
}

int teardown(void**) {
    if (!g_stage.root.empty() && g_stage.root.rfind("/tmp/teleop-stage-", 0) == 0) sh("rm -rf " + g_stage.root);
    return 0;
}

void need_stage() {
    if (geteuid() != 0) skip();
    if (!g_setup_error.empty()) fail_msg("%s", g_setup_error.c_str());
}

bool contains(const std::string& text, const std::string& what) { return text.find(what) != std::string::npos; }

void units_pass_systemd_analyze_verify(void**) {
    need_stage();
    // verify --root resolves the units' dependencies (sysinit.target, ...) and their commands inside
    // the root: give it the host's own units and ip(8), as on a box
    const std::string& r = g_stage.root;
    std::string out;
    assert_int_equal(sh("mkdir -p " + r + "/usr/lib/systemd " + r + "/usr/sbin && cp -a /usr/lib/systemd/system " + r +
                        "/usr/lib/systemd/ && cp /usr/sbin/ip " + r + "/usr/sbin/ip", &out), 0);
    const int rc = sh("cd / && systemd-analyze verify --man=no --root=" + r +
                      " /etc/systemd/system/teleopd-master.service /etc/systemd/system/teleopd-slave@can0.service "
                      "/etc/systemd/system/teleop-can@can0.service", &out);
    std::printf("systemd-analyze verify: exit %d\n%s", rc, out.c_str());
    assert_int_equal(rc, 0);
    assert_true(out.empty());
}

void installed_files_let_the_unit_user_work(void**) {
    need_stage();
    const group* g = getgrnam("teleop");
    assert_non_null(g);
    // configs root:teleop 0640 in a root:teleop 0750 directory
    struct stat st {};
    for (const char* f : {"", "master.toml", "slave.toml", "objects.toml"}) {
        const std::string p = f[0] ? g_stage.etc(f) : g_stage.root + "/etc/teleop";
        assert_int_equal(stat(p.c_str(), &st), 0);
        if (st.st_uid != 0 || st.st_gid != g->gr_gid || (st.st_mode & 07777) != (f[0] ? 0640u : 0750u))
            fail_msg("%s: uid %u gid %u mode %04o, want root:teleop %s", p.c_str(), st.st_uid, st.st_gid,
                     st.st_mode & 07777, f[0] ? "0640" : "0750");
    }
    // systemd finds sysusers.d and tmpfiles.d under /usr/local/lib for a /usr/local install
    const std::string lib = g_stage.root + g_stage.prefix + "/lib/";
    assert_true(contains(slurp(lib + "sysusers.d/teleop.conf"), "u teleop "));
    assert_true(contains(slurp(lib + "tmpfiles.d/teleop.conf"), "d /etc/teleop 0750 root teleop"));
    assert_int_equal(access((g_stage.root + "/usr/lib/tmpfiles.d/teleop.conf").c_str(), F_OK), -1);
    // the box-side half, for a copied stage too, names those paths
    const std::string setup = slurp(g_stage.root + g_stage.prefix + "/sbin/teleop-setup");
    assert_true(contains(setup, "LIB=/usr/local/lib\n") && contains(setup, "systemd-sysusers"));
    // /dev/cpu_dma_latency for the group (udev), the Falcon by serial, CAN adapters re-set up
    const std::string rules = g_stage.root + "/etc/udev/rules.d/";
    assert_true(contains(slurp(rules + "99-teleop-cpu-dma-latency.rules"),
                         "KERNEL==\"cpu_dma_latency\", SUBSYSTEM==\"misc\", GROUP=\"teleop\", MODE=\"0660\""));
    assert_true(contains(slurp(rules + "99-novint-falcon.rules"), "SYMLINK+=\"novint-falcon-$attr{serial}\""));
    assert_true(contains(slurp(rules + "99-teleop-can.rules"), "ENV{SYSTEMD_WANTS}+=\"teleop-can@%k.service\""));
    // a pre-flight failure (1), bad config (2), refused real-time (3), instance lock (9): no restart
    for (const char* u : {"teleopd-master.service", "teleopd-slave@.service"}) {
        auto s = deploy_test::unit_settings(g_stage.unit(u));
        assert_string_equal(s["RestartPreventExitStatus"].c_str(), "1 2 3 9");
        assert_string_equal(s["User"].c_str(), "teleop");
        assert_true(contains(s["ExecStartPre"], g_stage.prefix + "/bin/teleopd --check"));
    }
}

// Every installed program answers --help and --version with exit 0 and does nothing else.
void installed_programs_answer_help_and_version(void**) {
    need_stage();
    std::string out;
    assert_int_equal(sh("ls " + g_stage.root + g_stage.prefix + "/bin", &out), 0);
    std::istringstream names(out);
    int n = 0;
    for (std::string p; names >> p; ++n) {
        for (const char* opt : {"--help", "--version"}) {
            std::string text;
            const int rc = sh("timeout 10 " + g_stage.bin(p) + " " + opt + " </dev/null", &text);
            if (rc != 0 || text.empty() || (opt[2] == 'v' && !contains(text, p)))
                fail_msg("%s %s: exit %d, output:\n%s", p.c_str(), opt, rc, text.c_str());
        }
    }
    assert_true(n >= 6);
}

// Two network namespaces joined by a veth pair: the rig's two boxes.
struct TwoBoxes {
    std::string tag = std::to_string(getpid() % 100000);
    std::string nm = "tdep-m" + tag, ns = "tdep-s" + tag;
    bool up = false;
    TwoBoxes() {
        const std::string vm = "tdm" + tag, vs = "tds" + tag;
        up = sh("ip netns add " + nm + " && ip netns add " + ns + " && ip link add " + vm + " type veth peer name " + vs +
                " && ip link set " + vm + " netns " + nm + " && ip link set " + vs + " netns " + ns + " && ip -n " + nm +
                " addr add 10.214.0.1/24 dev " + vm + " && ip -n " + ns + " addr add 10.214.0.2/24 dev " + vs +
                " && ip -n " + nm + " link set " + vm + " up && ip -n " + ns + " link set " + vs + " up && ip -n " + nm +
                " link set lo up && ip -n " + ns + " link set lo up") == 0;
    }
    ~TwoBoxes() { sh("ip netns del " + nm + "; ip netns del " + ns); }
};

// The installed example config made into a rehearsal: emulated device, the veth addresses, paths
// inside the stage, best effort (this kernel is no PREEMPT_RT) and any CPU (the CI box has 2).
std::string rehearsal_config(const std::string& role, const std::string& self, const std::string& peer) {
    using deploy_test::set_key;
    std::string t = slurp(g_stage.etc(role + ".toml"));
    t = set_key(t, "devices", role == "master" ? "falcon" : "hand", "\"emulated\"");
    t = set_key(t, "link", "bind", "\"" + self + "\"");
    t = set_key(t, "link", "peer", "\"" + peer + "\"");
    t = set_key(t, "link", "key_file", "\"" + g_stage.etc("link.key") + "\"");
    t = set_key(t, "link", "lost_after", "250");  // a development kernel stalls now and then
    t = set_key(t, "rt", "policy", "\"best_effort\"");
    for (const char* l : {"io", "link", "estimator"}) {
        const int prio = l[0] == 'i' ? 90 : l[0] == 'l' ? 80 : 70;
        t = set_key(t, "rt", l, "{ priority = " + std::to_string(prio) + ", cpu = -1 }");
    }
    t = set_key(t, "telemetry", "name", "\"dep-" + role + "-" + std::to_string(getpid()) + "\"");
    if (role == "slave") {
        t = set_key(t, "can", "log_file", "\"" + g_stage.root + "/var/log/teleop/can.log\"");
        t = set_key(t, "emulation", "objects", "[\"tennis-ball\"]");
    } else {
        t = set_key(t, "devices", "falcon_firmware", "\"\"");  // the emulated Falcon runs its firmware
    }
    const std::string path = g_stage.etc("rehearsal-" + role + ".toml");
    std::ofstream(path) << t;
    sh("chgrp teleop " + path + " && chmod 0640 " + path);
    return path;
}

std::string status_field(pid_t pid, const char* field) {
    std::istringstream in(slurp("/proc/" + std::to_string(pid) + "/status"));
    for (std::string l; std::getline(in, l);)
        if (l.rfind(field, 0) == 0) return l.substr(std::strlen(field));
    return "";
}

void installed_pair_runs_as_the_unit_user_in_two_namespaces(void**) {
    need_stage();
    TwoBoxes boxes;
    if (!boxes.up) fail_msg("cannot make two network namespaces joined by a veth pair (needs root and iproute2)");
    const std::string& r = g_stage.root;
    std::string out;
    // the key as docs/deploy.md makes it, with the one rule: root:teleop 0640
    assert_int_equal(sh(g_stage.bin("teleop-keygen") + " --group teleop " + g_stage.etc("link.key"), &out), 0);
    // LogsDirectory=teleop: /var/log/teleop owned by the unit user; the instance locks' RuntimeDirectory
    assert_int_equal(sh("install -d -o teleop -g teleop -m 0750 " + r + "/var/log/teleop " + r + "/run/teleop"), 0);
    setenv("TELEOP_LOCK_DIR", (r + "/run/teleop").c_str(), 1);
    const std::string mc = rehearsal_config("master", "10.214.0.1", "10.214.0.2");
    const std::string sc = rehearsal_config("slave", "10.214.0.2", "10.214.0.1");
    const std::string mu = g_stage.unit("teleopd-master.service"), su = g_stage.unit("teleopd-slave@.service");
    const std::string note = deploy_test::apply_unit_limits(mu);
    if (!note.empty()) std::printf("note: %s\n", note.c_str());

    // ExecStartPre as the unit runs it
    for (const auto& [unit, cfg, net] : {std::tuple{mu, mc, boxes.nm}, std::tuple{su, sc, boxes.ns}}) {
        std::string check;
        auto argv = deploy_test::as_unit(unit, net, {g_stage.bin("teleopd"), "--check", "--config", cfg});
        std::string cmd;
        for (const std::string& a : argv) cmd += "'" + a + "' ";
        const int rc = sh(cmd, &check);
        std::printf("%s --check: exit %d\n%s", cfg.c_str(), rc, check.c_str());
        assert_int_equal(rc, 0);
        assert_true(contains(check, "pre-flight: ok"));
        assert_false(contains(check, "FIX"));
        // the documented pre-flight as root: --as-unit reads the installed unit and judges for its user
        setenv("TELEOP_UNIT_DIR", (r + "/etc/systemd/system").c_str(), 1);
        const int rc_root = sh("/usr/sbin/ip netns exec " + net + " " + g_stage.bin("teleopd") + " --check --as-unit --config " + cfg, &check);
        unsetenv("TELEOP_UNIT_DIR");
        std::printf("as root, --as-unit: exit %d\n%s", rc_root, check.c_str());
        assert_int_equal(rc_root, 0);
        assert_true(contains(check, "RLIMIT_RTPRIO          95 (CAP_SYS_NICE)"));
        assert_true(contains(check, "config readable        by the unit user"));
    }

    std::string err;
    tools::Child slave = tools::spawn("slave", deploy_test::as_unit(su, boxes.ns, {g_stage.bin("teleopd"), "--config", sc}),
                                      r + "/slave.log", &err);
    tools::Child master = tools::spawn("master", deploy_test::as_unit(mu, boxes.nm, {g_stage.bin("teleopd"), "--config", mc}),
                                       r + "/master.log", &err);
    assert_true(slave.pid > 0 && master.pid > 0);
    const auto connected = [&](const std::string& log) { return contains(slurp(r + "/" + log), "link: session up"); };
    const bool up = test::wait_until([&] { return connected("master.log") && connected("slave.log"); }, 30.0);
    // each runs as the unit user with exactly the unit's capabilities (CAP_IPC_LOCK 14, CAP_SYS_NICE 23)
    const passwd* pw = getpwnam("teleop");
    assert_non_null(pw);
    const std::string uid = status_field(master.pid, "Uid:"), caps = status_field(slave.pid, "CapAmb:");
    tools::signal(master, SIGTERM);
    tools::signal(slave, SIGTERM);
    const bool m_done = tools::wait_for(master, 15), s_done = tools::wait_for(slave, 15);
    if (!m_done) tools::signal(master, SIGKILL);
    if (!s_done) tools::signal(slave, SIGKILL);
    tools::wait_for(master, 5);
    tools::wait_for(slave, 5);
    std::printf("master:\n%s\nslave:\n%s\n", slurp(r + "/master.log").c_str(), slurp(r + "/slave.log").c_str());
    assert_true(up);
    // both boxes name the same key, as teleop-keygen --check does
    std::string kc;
    assert_int_equal(sh(g_stage.bin("teleop-keygen") + " --check " + g_stage.etc("link.key"), &kc), 0);
    const std::size_t at = kc.find("fingerprint ");
    assert_true(at != std::string::npos);
    const std::string fp = kc.substr(at, 12 + 16);
    assert_true(contains(kc, "root:teleop 0640"));
    assert_true(contains(slurp(r + "/master.log"), "key fingerprint " + fp.substr(12)));
    assert_true(contains(slurp(r + "/slave.log"), "key fingerprint " + fp.substr(12)));
    assert_true(contains(uid, "\t" + std::to_string(pw->pw_uid) + "\t"));
    assert_string_equal(caps.c_str(), "\t0000000000804000");
    assert_true(m_done && s_done);
    assert_int_equal(master.status, 0);
    assert_int_equal(slave.status, 0);
}

}  // namespace

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test(units_pass_systemd_analyze_verify),
        cmocka_unit_test(installed_files_let_the_unit_user_work),
        cmocka_unit_test(installed_programs_answer_help_and_version),
        cmocka_unit_test(installed_pair_runs_as_the_unit_user_in_two_namespaces),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
