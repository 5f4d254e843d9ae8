// Master and slave endpoints on real UDP sockets, in real time at 1 kHz, through the
// fault-injecting build/bin/udp-relay (drops, duplicates, reordering, corruption, forgeries from
// another address and with another key, replays, and a cut that loses the link). Assertions are
// on what was applied and counted, never on timing. Needs `make build/bin/udp-relay` first
// (`make test` builds every program before it runs the suites).
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <spawn.h>
#include <string>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "ipc/link/endpoint.hpp"
#include "ipc/link/udp.hpp"
#include "tests/ipc/link/harness.hpp"
#include "tests/support/ports.hpp"
#include "tests/support/wait.hpp"
// cmocka.h defines fail() as a macro: include it after the standard headers.
#include "tests/support/cmocka.hpp"

extern char** environ;

using namespace teleop::link;
using namespace teleop::link::test;

namespace {

constexpr const char* kRelay = "build/bin/udp-relay";

teleop::rt::Nanos mono() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<teleop::rt::Nanos>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

struct Run {
    std::uint64_t applied = 0, out_of_order = 0, epochs = 0, max_quiet_following = 0;
    LinkState final_state = LinkState::kDown;
    std::uint64_t drops[kDropReasons] = {};
};

Run run_through_relay(std::vector<std::string> faults, int cycles) {
    char dir[] = "/tmp/test_link_relay.XXXXXX";
    if (!mkdtemp(dir)) fail_msg("mkdtemp");
    const std::string forge_key = std::string(dir) + "/forge.key";
    std::string err;
    if (!write_key_file(forge_key, &err)) fail_msg("%s", err.c_str());

    UdpDatagram mu, su;
    if (!mu.open({0x7F000001, 0}, {}, &err) || !su.open({0x7F000001, 0}, {}, &err)) fail_msg("%s", err.c_str());
    const std::vector<std::uint16_t> relay_ports = teleop::test::free_udp_ports(2);
    if (relay_ports.empty()) fail_msg("no free UDP ports");
    const std::uint16_t rm = relay_ports[0], rs = relay_ports[1];
    std::vector<std::string> args = {kRelay, "--listen-master", std::to_string(rm), "--listen-slave", std::to_string(rs),
                                     "--master", "127.0.0.1:" + std::to_string(mu.local().port),
                                     "--slave", "127.0.0.1:" + std::to_string(su.local().port),
                                     "--seed", "7", "--duration", "20", "--forge-key", forge_key};
    args.insert(args.end(), faults.begin(), faults.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    if (posix_spawn(&pid, kRelay, nullptr, nullptr, argv.data(), environ) != 0) fail_msg("cannot start %s", kRelay);
    // ready when the relay has bound both ports (or it died: say so rather than time out)
    int status = 0;
    bool exited = false;
    const bool ready = teleop::test::wait_until(
        [&] {
            exited = exited || waitpid(pid, &status, WNOHANG) == pid;
            return exited || (teleop::test::udp_port_bound(rm) && teleop::test::udp_port_bound(rs));
        },
        30.0);
    if (exited || !ready) {
        if (!exited) {
            kill(pid, SIGKILL);
            waitpid(pid, &status, 0);
        }
        fail_msg("%s did not bind ports %u and %u (%s)", kRelay, unsigned{rm}, unsigned{rs}, exited ? "it exited" : "30 s");
    }

    const PeerAddr relay_m{0x7F000001, rm}, relay_s{0x7F000001, rs};
    mu.set_peer(relay_m);
    su.set_peer(relay_s);
    EndpointConfig c;
    c.role = Role::kMaster;
    c.peer = relay_m;
    Endpoint master(c, test_key(9), mu, NonceSource(21));
    c.role = Role::kSlave;
    c.peer = relay_s;
    Endpoint slave(c, test_key(9), su, NonceSource(22));

    Run r;
    double last = -1;
    std::uint64_t epoch = 0, quiet = 0;
    timespec next{};
    clock_gettime(CLOCK_MONOTONIC, &next);
    for (int i = 0; i < cycles; ++i) {
        next.tv_nsec += 1'000'000;
        if (next.tv_nsec >= 1'000'000'000) { next.tv_nsec -= 1'000'000'000; ++next.tv_sec; }
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
        const auto now = mono();
        // On a loaded machine the thread may wake late; skip the missed ticks rather than run
        // them back to back (the relay, another process, needs real time between our cycles).
        if (now > static_cast<teleop::rt::Nanos>(next.tv_sec) * 1'000'000'000 + next.tv_nsec + 1'000'000) {
            next.tv_sec = static_cast<time_t>(now / 1'000'000'000);
            next.tv_nsec = static_cast<long>(now % 1'000'000'000);
        }
        master.poll(now);
        const SafetyDecision& sd = slave.poll(now);
        if (slave.epoch() != epoch) { epoch = slave.epoch(); last = -1; }
        if (slave.fresh()) {
            if (slave.command().finger[0] <= last) ++r.out_of_order;
            last = slave.command().finger[0];
            ++r.applied;
            quiet = 0;
        } else if (++quiet >= 20 && sd.follow) {
            ++r.max_quiet_following;
        }
        MasterCommand cmd;
        cmd.finger[0] = static_cast<double>(i);
        cmd.k_p = 1.0;
        master.send(now, cmd);
        slave.send(now, SlaveReport{});
        r.final_state = sd.state;
    }
    kill(pid, SIGTERM);
    waitpid(pid, &status, 0);
    std::system((std::string("rm -rf ") + dir).c_str());
    r.epochs = slave.epoch();
    for (std::size_t k = 0; k < kDropReasons; ++k) r.drops[k] = slave.counters().drops(static_cast<DropReason>(k));
    print_message("  applied %llu, epochs %llu, drops: wrong_peer %llu unauthenticated %llu replayed %llu stale %llu malformed %llu\n",
                  static_cast<unsigned long long>(r.applied), static_cast<unsigned long long>(r.epochs),
                  static_cast<unsigned long long>(r.drops[static_cast<int>(DropReason::kWrongPeer)]),
                  static_cast<unsigned long long>(r.drops[static_cast<int>(DropReason::kUnauthenticated)]),
                  static_cast<unsigned long long>(r.drops[static_cast<int>(DropReason::kReplayed)]),
                  static_cast<unsigned long long>(r.drops[static_cast<int>(DropReason::kStale)]),
                  static_cast<unsigned long long>(r.drops[static_cast<int>(DropReason::kMalformed)]));
    return r;
}

std::uint64_t drops(const Run& r, DropReason d) { return r.drops[static_cast<std::size_t>(d)]; }

int check_relay(void**) {
    struct stat st {};
    if (::stat(kRelay, &st) != 0) {
        std::fprintf(stderr, "%s is missing: run `make %s` (make test builds it)\n", kRelay, kRelay);
        return -1;
    }
    return 0;
}

}  // namespace

static void faults_and_forgeries(void**) {
    const Run r = run_through_relay({"--drop", "0.05", "--dup", "0.2", "--reorder", "0.2", "--reorder-delay", "2",
                                     "--corrupt", "0.05", "--forge-addr-every", "50", "--forge-every", "40",
                                     "--replay-every", "30"},
                                    1500);
    assert_int_equal(r.out_of_order, 0);
    assert_int_equal(r.max_quiet_following, 0);
    assert_true(r.applied > 100);
    // Datagrams forged from another address reach the endpoint (wrong_peer) only before the first
    // session; after it the socket is connect()ed and the kernel drops them (test_link_udp).
    assert_true(drops(r, DropReason::kUnauthenticated) > 0);
    assert_true(drops(r, DropReason::kReplayed) + drops(r, DropReason::kStale) > 0);
}

static void cut_loses_link_and_handshake_resumes(void**) {
    const Run r = run_through_relay({"--cut", "0.5,0.3"}, 1500);
    assert_int_equal(r.out_of_order, 0);
    assert_int_equal(r.max_quiet_following, 0);
    // The cut ended the first session and a fresh handshake began another. (Whether the link is
    // up in the very last cycle depends on how the shared machine scheduled us: not asserted.)
    assert_true(r.epochs >= 2);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(faults_and_forgeries),
        cmocka_unit_test(cut_loses_link_and_handshake_resumes),
    };
    return cmocka_run_group_tests(tests, check_relay, nullptr);
}
