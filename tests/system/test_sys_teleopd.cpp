// teleopd as a program: bad configs of every kind get their specific message and exit code, and
// master and slave as two processes run a pre-contact and a grasp over UDP on loopback and, with
// two real network stacks, across a veth pair between two network namespaces. Faults on one box:
// frozen (SIGSTOP/SIGCONT), a second instance on the same devices, a FIFO as its config or key, an
// unwritable --results, its telemetry segment truncated under it.
#include <chrono>
#include <csignal>
#include <filesystem>
#include <cstring>
#include <sys/stat.h>
#include <thread>
#include <fstream>
#include <sstream>
#include <vector>
#include <cstdio>
#include <string>
#include <sys/stat.h>

#include "ipc/telemetry_layout.hpp"
#include "ipc/telemetry_reader.hpp"
#include "ipc/telemetry_writer.hpp"
#include "rt/app/telemetry.hpp"
#include "rt/teleopd/exit_codes.hpp"
#include "tests/system/sys_files.hpp"
#include "tools/common/child.hpp"
#include "tests/support/ports.hpp"
#include "tests/support/wait.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop;
using sys_test::Scratch;

namespace {

// Runs teleopd with `args`, returns its exit code and output.
int run_teleopd(const Scratch& s, const std::vector<std::string>& args, std::string* out, double timeout = 20) {
    std::vector<std::string> argv{sys_test::bin("teleopd")};
    for (const std::string& a : args) argv.push_back(a);
    std::string err;
    tools::Child c = tools::spawn("teleopd", argv, s.dir + "/out.log", &err);
    if (c.pid < 0) fail_msg("%s", err.c_str());
    if (!tools::wait_for(c, timeout)) {
        tools::signal(c, SIGKILL);
        tools::wait_for(c, 5);
        fail_msg("teleopd %s did not exit", args.back().c_str());
    }
    *out = s.read("out.log");
    return c.status;
}

void expect_config_error(const Scratch& s, const std::string& text, const std::string& message, bool check = false) {
    const std::string path = s.write("bad.toml", text);
    std::string out;
    const int code = check ? run_teleopd(s, {"--check", "--config", path}, &out) : run_teleopd(s, {"--config", path}, &out);
    if (code != teleopd::kConfig || out.find(message) == std::string::npos)
        fail_msg("config:\n%s\nexit %d (want %d), output:\n%s\nwanted: %s", text.c_str(), code, teleopd::kConfig,
                 out.c_str(), message.c_str());
}

// Readiness by telemetry: polls the box's "loops" channel until its first loop has ticked `ticks`
// times (the loops run, start-up is over); false if the box exits or the bound passes.
bool wait_for_ticks(const std::string& segment, std::uint64_t ticks, const tools::Child& owner, double timeout_s = 20) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    if (!tools::wait_for_segment(segment, timeout_s, owner)) return false;
    while (std::chrono::steady_clock::now() < end) {
        auto r = ipc::SegmentReader::open(segment);
        if (r) {
            auto c = r.value().cursor("loops", ipc::ChannelCursor::Start::oldest);
            app::LoopsSample s{};
            while (c && c.value().next(&s) == ipc::ChannelCursor::Poll::sample)
                if (s.ticks[0] >= ticks) return true;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
}

std::string segment_bytes(const std::string& segment) {
    std::ifstream in(ipc::segment_path(segment), std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    return bytes.str();
}

std::size_t count(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
}

// A slave alone (its master never comes): emulated hand, its own segment, options added to [rt].
std::string lone_slave(const Scratch& s, const std::string& file, int port, const std::string& segment,
                       const std::string& rt_extra = "", const std::string& tail = "") {
    std::string t = sys_test::box_config("slave", "127.0.0.1", port, "127.0.0.1", port + 1, segment, "");
    const std::string rt = "[rt]\npolicy = \"best_effort\"\n";
    t.replace(t.find(rt), rt.size(), rt + rt_extra);
    return s.write(file, t + tail);
}

const char* kGood = "role = \"slave\"\n[devices]\nhand = \"emulated\"\n[link]\npeer = \"127.0.0.1\"\nkey_file = \"link.key\"\n";

}  // namespace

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
                        "bad.toml:8: key 'emulation.objects': must be an array of 1 to 16 object names, kebab-case ids");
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

// One object, pre-contact and three squeezes, as two processes; `prefix_m`/`prefix_s` run a box in
// a network namespace ("ip netns exec NS").
void two_boxes(const Scratch& s, const std::string& m_addr, const std::string& s_addr, int m_port, int s_port,
               std::vector<std::string> prefix_m, std::vector<std::string> prefix_s) {
    const std::string tag = std::to_string(getpid());
    const std::string sc = s.write("slave.toml", sys_test::box_config("slave", s_addr, s_port, m_addr, m_port, "sys-s-" + tag,
                                                                     "objects = [\"tennis-ball\"]"));
    const std::string mc = s.write("master.toml", sys_test::box_config("master", m_addr, m_port, s_addr, s_port, "sys-m-" + tag,
                                                                      "operator = \"exp2\"\ntrials = 1"));
    std::string err;
    prefix_s.insert(prefix_s.end(), {sys_test::bin("teleopd"), "--config", sc, "--duration", "60"});
    prefix_m.insert(prefix_m.end(), {sys_test::bin("teleopd"), "--config", mc, "--duration", "60", "--results", s.dir + "/trials.csv"});
    tools::Child slave = tools::spawn("slave", prefix_s, s.dir + "/slave.log", &err);
    assert_true(tools::wait_for_segment("sys-s-" + tag, 20, slave));
    tools::Child master = tools::spawn("master", prefix_m, s.dir + "/master.log", &err);
    const bool done = tools::wait_for(master, 60);
    tools::signal(slave, SIGINT);
    const bool stopped = tools::wait_for(slave, 10);
    if (!done) { tools::signal(master, SIGKILL); tools::wait_for(master, 5); }
    std::printf("master:\n%s\nslave:\n%s\ntrials:\n%s\n", s.read("master.log").c_str(), s.read("slave.log").c_str(),
                s.read("trials.csv").c_str());
    assert_true(done && master.status == 0);
    assert_true(stopped && slave.status == 0);
    const std::string trials = s.read("trials.csv");
    assert_non_null(strstr(trials.c_str(), "\n1,1,kp_set,none,"));
}

// Master and slave as processes with the fault-injecting relay between them: loss, bursts,
// duplicates, reordering, delay, corruption, and forged packets from another address, with another
// key, and replays. The pre-contact and the grasp still run; every forgery is dropped and counted;
// the caps hold (the boxes' own maxima in their summaries).
static void two_processes_through_a_faulty_relay(void**) {
    Scratch s;
    const std::string tag = std::to_string(getpid());
    std::string err;
    std::string other_key = s.dir + "/other.key";
    teleop::link::write_key_file(other_key, &err);
    // master, relay's master side, relay's slave side, slave
    const std::vector<std::uint16_t> p = test::free_udp_ports(4);
    if (p.empty()) fail_msg("no free UDP ports");
    const auto port = [&](std::size_t i) { return std::to_string(p[i]); };
    const std::string sc = s.write("slave.toml", sys_test::box_config("slave", "127.0.0.1", p[3], "127.0.0.1", p[2],
                                                                     "rly-s-" + tag, "objects = [\"ocean-ball\"]"));
    const std::string mc = s.write("master.toml", sys_test::box_config("master", "127.0.0.1", p[0], "127.0.0.1", p[1],
                                                                      "rly-m-" + tag, "operator = \"exp2\"\ntrials = 1"));
    tools::Child relay = tools::spawn(
        "relay", {sys_test::bin("udp-relay"), "--listen-master", port(1), "--listen-slave", port(2), "--master",
                  "127.0.0.1:" + port(0), "--slave", "127.0.0.1:" + port(3), "--seed", "5", "--duration", "70", "--drop", "0.03",
                  "--burst", "0.002,0.3", "--reorder", "0.03", "--dup", "0.03", "--corrupt", "0.01", "--jitter", "1",
                  "--forge-addr-every", "50", "--forge-key", other_key, "--forge-every", "40", "--replay-every", "30"},
        s.dir + "/relay.log", &err);
    assert_true(relay.pid > 0);
    assert_true(test::wait_until([&] { return test::udp_port_bound(p[1]) && test::udp_port_bound(p[2]); }, 30.0));
    tools::Child slave = tools::spawn("slave", {sys_test::bin("teleopd"), "--config", sc, "--duration", "65"},
                                      s.dir + "/slave.log", &err);
    assert_true(tools::wait_for_segment("rly-s-" + tag, 20, slave));
    tools::Child master = tools::spawn("master", {sys_test::bin("teleopd"), "--config", mc, "--duration", "65", "--results",
                                                  s.dir + "/trials.csv"},
                                       s.dir + "/master.log", &err);
    const bool done = tools::wait_for(master, 70);
    tools::signal(slave, SIGINT);
    tools::wait_for(slave, 10);
    tools::signal(relay, SIGINT);
    tools::wait_for(relay, 5);
    if (!done) { tools::signal(master, SIGKILL); tools::wait_for(master, 5); }
    const std::string ml = s.read("master.log"), sl = s.read("slave.log");
    std::printf("master:\n%s\nslave:\n%s\nrelay:\n%s\ntrials:\n%s\n", ml.c_str(), sl.c_str(), s.read("relay.log").c_str(),
                s.read("trials.csv").c_str());
    assert_true(done && master.status == 0 && slave.status == 0);
    assert_non_null(strstr(s.read("trials.csv").c_str(), "\n1,1,kp_set,none,"));
    // every kind of forgery was seen and dropped for its reason (the relay aims them at one side each);
    // packets forged from another address are dropped by the kernel once the session is up (the
    // socket is connect()ed to the peer, docs/protocol.md), so wrong_peer is not expected here
    const std::string both = ml + sl;
    for (const char* reason : {"unauthenticated", "replayed"}) assert_non_null(strstr(both.c_str(), reason));
    double max_force = 0, max_pre = 0, max_fm = 0;
    assert_int_equal(std::sscanf(strstr(sl.c_str(), "hand: max finger force"), "hand: max finger force %lf N (pre-contact %lf N)",
                                 &max_force, &max_pre), 2);
    assert_int_equal(std::sscanf(strstr(ml.c_str(), "falcon: max force feedback"), "falcon: max force feedback %lf", &max_fm), 1);
    assert_true(max_force < 7.5 && max_pre < 3.0 && max_fm <= 8.9);
}

static void two_processes_over_loopback(void**) {
    Scratch s;
    const std::vector<std::uint16_t> p = test::free_udp_ports(2);
    if (p.empty()) fail_msg("no free UDP ports");
    two_boxes(s, "127.0.0.1", "127.0.0.1", p[0], p[1], {}, {});
}

static void two_network_namespaces_over_veth(void**) {
    // Two real network stacks, as two boxes: ns M (10.213.0.1) -- veth -- ns S (10.213.0.2).
    const std::string tag = std::to_string(getpid() % 100000);
    const std::string nm = "teleop-m" + tag, ns = "teleop-s" + tag;
    const std::string setup = "ip netns add " + nm + " && ip netns add " + ns + " && ip link add vm" + tag +
                              " type veth peer name vs" + tag + " && ip link set vm" + tag + " netns " + nm +
                              " && ip link set vs" + tag + " netns " + ns + " && ip -n " + nm + " addr add 10.213.0.1/24 dev vm" +
                              tag + " && ip -n " + ns + " addr add 10.213.0.2/24 dev vs" + tag + " && ip -n " + nm +
                              " link set vm" + tag + " up && ip -n " + ns + " link set vs" + tag + " up && ip -n " + nm +
                              " link set lo up && ip -n " + ns + " link set lo up";
    const std::string teardown = "ip netns del " + nm + " 2>/dev/null; ip netns del " + ns + " 2>/dev/null";
    if (std::system(setup.c_str()) != 0) {
        std::system(teardown.c_str());
        fail_msg("cannot make two network namespaces joined by a veth pair (needs root and iproute2): %s", setup.c_str());
    }
    Scratch s;
    // fixed ports are safe here: each run has two network stacks of its own
    two_boxes(s, "10.213.0.1", "10.213.0.2", 47910, 47911, {"/usr/sbin/ip", "netns", "exec", nm},
              {"/usr/sbin/ip", "netns", "exec", ns});
    std::system(teardown.c_str());
}

// SIGSTOP for 1 s, then SIGCONT: the supervisor, frozen with the loops, still sees the gap and
// trips (safe state, exit 6) with a line naming the loop and the stall's length.
static void a_frozen_box_trips_the_supervisor(void**) {
    Scratch s;
    const std::string seg = "stl-" + std::to_string(getpid());
    const std::string cfg = lone_slave(s, "slave.toml", 47940, seg, "stall_trip_ms = 300\n");
    std::string err;
    tools::Child c = tools::spawn("slave", {sys_test::bin("teleopd"), "--config", cfg, "--duration", "30"},
                                  s.dir + "/slave.log", &err);
    assert_true(wait_for_ticks(seg, 500, c));
    tools::signal(c, SIGSTOP);
    std::this_thread::sleep_for(std::chrono::seconds(1));  // the fault itself: a 1 s freeze
    tools::signal(c, SIGCONT);
    const bool exited = tools::wait_for(c, 20);
    if (!exited) { tools::signal(c, SIGKILL); tools::wait_for(c, 5); }
    const std::string out = s.read("slave.log");
    std::printf("%s", out.c_str());
    assert_true(exited);
    assert_int_equal(c.status, teleopd::kTripped);
    assert_non_null(strstr(out.c_str(), "stalled for"));
    assert_non_null(strstr(out.c_str(), "(rt.stall_trip_ms = 300): safe state, stopping"));
    assert_non_null(strstr(out.c_str(), "hand: max finger force"));  // the safe shutdown ran to its summary
    // the trip reached main() through the chores loop (rt.telemetry: priority 0 = SCHED_OTHER)
    assert_non_null(strstr(out.c_str(), "loop chores       prio  0:"));
}

// A second slave with another port but the same devices (CAN log, telemetry name) stops before it
// touches anything, naming the first one's pid; the first one's CAN log and segment are unharmed
// byte for byte and its hand was started once (the log's enumeration frame "001#05" once).
static void a_second_instance_never_harms_the_running_one(void**) {
    Scratch s;
    const std::string seg = "dup-" + std::to_string(getpid());
    const std::string can = "[can]\nlog_file = \"can.log\"\n";
    const std::string first = lone_slave(s, "first.toml", 47950, seg, "", can);
    const std::string second = lone_slave(s, "second.toml", 47960, seg, "", can);
    std::string err;
    tools::Child a = tools::spawn("first", {sys_test::bin("teleopd"), "--config", first, "--duration", "60"},
                                  s.dir + "/first.log", &err);
    assert_true(wait_for_ticks(seg, 300, a));
    std::string log_before;
    for (int i = 0; i < 200 && count(log_before = s.read("can.log"), " 001#05\n") == 0; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    assert_int_equal(count(log_before, " 001#05\n"), 1);
    const std::string seg_before = segment_bytes(seg);
    assert_true(seg_before.size() >= sizeof(ipc::layout::SegmentHeader));

    std::string out;
    const int code = run_teleopd(s, {"--config", second, "--duration", "20"}, &out);
    std::printf("second:\n%s", out.c_str());
    assert_int_equal(code, teleopd::kInUse);
    assert_non_null(strstr(out.c_str(), ("in use by pid " + std::to_string(a.pid)).c_str()));

    assert_false(tools::wait_for(a, 0));  // the first is still running
    const std::string log_after = s.read("can.log");
    assert_true(log_after.size() >= log_before.size());
    assert_true(log_after.compare(0, log_before.size(), log_before) == 0);
    assert_true(log_after.find('\0') == std::string::npos);
    assert_int_equal(count(log_after, " 001#05\n"), 1);
    const std::string seg_after = segment_bytes(seg);
    const auto* h = reinterpret_cast<const ipc::layout::SegmentHeader*>(seg_before.data());
    assert_true(seg_after.size() == seg_before.size());
    assert_memory_equal(seg_after.data(), seg_before.data(), h->header_bytes);  // header and layout
    assert_int_equal(h->writer_pid, a.pid);
    assert_true(wait_for_ticks(seg, 1500, a));  // and its loops carry on

    tools::signal(a, SIGINT);
    assert_true(tools::wait_for(a, 10));
    assert_int_equal(a.status, 0);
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

// `truncate -s 0` of the live segment: the slave is not killed by SIGBUS; it says what happened,
// runs its safe shutdown (to its summary) and exits 8.
static void a_truncated_segment_stops_the_slave_safely(void**) {
    Scratch s;
    const std::string seg = "trn-" + std::to_string(getpid());
    const std::string cfg = lone_slave(s, "slave.toml", 47990, seg);
    std::string err;
    tools::Child c = tools::spawn("slave", {sys_test::bin("teleopd"), "--config", cfg, "--duration", "30"},
                                  s.dir + "/slave.log", &err);
    assert_true(wait_for_ticks(seg, 300, c));
    assert_int_equal(truncate(ipc::segment_path(seg).c_str(), 0), 0);
    const bool exited = tools::wait_for(c, 20);
    if (!exited) { tools::signal(c, SIGKILL); tools::wait_for(c, 5); }
    const std::string out = s.read("slave.log");
    std::printf("%s", out.c_str());
    assert_true(exited);
    assert_int_equal(c.status, teleopd::kTelemetry);
    assert_non_null(strstr(out.c_str(), "was truncated by another process: safe state, stopping"));
    assert_non_null(strstr(out.c_str(), "hand: max finger force"));
}

int main() {
    // The boxes' instance locks in a directory of this run (not /run/teleop, where every run's
    // pid-named segments would leave a lock file): the default's logic is the same.
    char locks[] = "/tmp/teleop-locks-test-XXXXXX";
    const bool own_locks = mkdtemp(locks) != nullptr;
    if (own_locks) setenv("TELEOP_LOCK_DIR", locks, 1);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(bad_configs_exit_2_with_their_message),
        cmocka_unit_test(preflight_reports_every_line),
        cmocka_unit_test(a_frozen_box_trips_the_supervisor),
        cmocka_unit_test(a_second_instance_never_harms_the_running_one),
        cmocka_unit_test(special_files_are_refused_at_start),
        cmocka_unit_test(a_truncated_segment_stops_the_slave_safely),
        cmocka_unit_test(two_processes_over_loopback),
        cmocka_unit_test(two_processes_through_a_faulty_relay),
        cmocka_unit_test(two_network_namespaces_over_veth),
    };
    const int failed = cmocka_run_group_tests(tests, nullptr, nullptr);
    std::error_code ignored;
    if (own_locks) std::filesystem::remove_all(locks, ignored);
    return failed;
}
