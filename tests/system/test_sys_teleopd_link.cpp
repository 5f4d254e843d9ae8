// Master and slave as two processes run a pre-contact and a grasp over UDP on loopback, through
// the fault-injecting relay, and, with two real network stacks, across a veth pair between two
// network namespaces.
#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "tests/system/teleopd_run.hpp"
#include "tests/support/ports.hpp"
#include "tests/support/wait.hpp"

using namespace teleop;
using namespace sys_test;

// The haptic lineage across the two processes (docs/performance.md §1): while the master runs, its
// telemetry shows forces naming the grip sample they reflect, with the fingers touching, and each
// one's stages add up to its delay: the stamps crossed both links and both boxes' rings. (No
// figure is asserted: real time sets them, bench-link prints them.) False if none was seen.
static bool lineage_crosses_the_boxes(const std::string& segment, tools::Child& master) {
    if (!tools::wait_for_segment(segment, 20, master)) return false;
    std::optional<ipc::SegmentReader> reader;  // opened once its header is written
    std::optional<ipc::ChannelCursor> cursor;
    std::uint64_t seen = 0;
    auto enough = [&]() {
        if (!cursor) {
            auto r = ipc::SegmentReader::open(segment);
            if (!r) return false;
            reader.emplace(std::move(r).value());
            auto c = reader->cursor("master", ipc::ChannelCursor::Start::oldest);
            if (!c) fail_msg("the master segment has no master channel");
            cursor.emplace(c.value());
        }
        app::MasterSample m{};
        while (cursor->next(&m) == ipc::ChannelCursor::Poll::sample) {
            if (m.lineage_grip_ns == 0 || m.contact == 0) continue;
            const double sum = m.lineage_master_ms + m.lineage_link_ms + m.lineage_slave_ms + m.lineage_can_ms +
                               m.lineage_report_ms + m.lineage_force_ms;
            if (std::fabs(sum - m.lineage_ms) > 1e-9 || m.lineage_ms <= 0 || m.lineage_can_ms <= 0 ||
                m.lineage_grip_ns >= m.t_ns)
                fail_msg("lineage at t %lld: total %.3f ms, stages sum %.3f (can %.3f), grip %lld",
                         static_cast<long long>(m.t_ns), m.lineage_ms, sum, m.lineage_can_ms,
                         static_cast<long long>(m.lineage_grip_ns));
            ++seen;
        }
        return seen >= 100;
    };
    // the bound is for a broken run; the master ends its trial well inside it
    return test::wait_until([&]() { return enough() || tools::wait_for(master, 0); }, 60) && seen >= 100;
}

// One object, pre-contact and three squeezes, as two processes; `prefix_m`/`prefix_s` run a box in
// a network namespace ("ip netns exec NS").
static void two_boxes(const Scratch& s, const std::string& m_addr, const std::string& s_addr, int m_port, int s_port,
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
    const bool lineage = lineage_crosses_the_boxes("sys-m-" + tag, master);
    const bool done = tools::wait_for(master, 60);
    tools::signal(slave, SIGINT);
    const bool stopped = tools::wait_for(slave, 10);
    if (!done) { tools::signal(master, SIGKILL); tools::wait_for(master, 5); }
    std::printf("master:\n%s\nslave:\n%s\ntrials:\n%s\n", s.read("master.log").c_str(), s.read("slave.log").c_str(),
                s.read("trials.csv").c_str());
    assert_true(done && master.status == 0);
    assert_true(stopped && slave.status == 0);
    assert_true(lineage);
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

TELEOPD_SUITE_MAIN(
    cmocka_unit_test(two_processes_over_loopback),
    cmocka_unit_test(two_processes_through_a_faulty_relay),
    cmocka_unit_test(two_network_namespaces_over_veth))
