// The link under every fault the in-memory link can make, several seeds each: the safety decision
// holds in every cycle, nothing is applied out of order or corrupted, and the per-packet hot path
// (poll + send) does not allocate.
#include <cmath>

#include "tests/ipc/link/harness.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/alloc_interpose.hpp"
// cmocka.h defines fail() as a macro: include it after the standard headers.
#include "tests/support/cmocka.hpp"

using namespace teleop::link;
using namespace teleop::link::test;
using teleop::rt::kMillisecond;

namespace {

struct Case {
    const char* name;
    LinkFaults faults;
    bool forge = false;  // also inject forged packets (other address, other key, replays)
};

LinkFaults make(double loss, double burst_start, double burst_end, double reorder, double dup,
                double corrupt, teleop::rt::Nanos delay, teleop::rt::Nanos jitter) {
    LinkFaults f;
    f.loss = loss;
    f.burst_start = burst_start;
    f.burst_end = burst_end;
    f.reorder = reorder;
    f.duplicate = dup;
    f.corrupt = corrupt;
    f.delay = delay;
    f.jitter = jitter;
    return f;
}

const Case kCases[] = {
    {"clean", make(0, 0, 1, 0, 0, 0, 0, 0)},
    {"delay+jitter", make(0, 0, 1, 0, 0, 0, 2 * kMillisecond, 3 * kMillisecond)},
    {"loss 20%", make(0.2, 0, 1, 0, 0, 0, 0, 0)},
    {"burst loss", make(0, 0.01, 0.04, 0, 0, 0, 0, 0)},  // mean burst 25 datagrams: losses
    {"reorder 30%", make(0, 0, 1, 0.3, 0, 0, kMillisecond, 0)},
    {"duplicate 30%", make(0, 0, 1, 0, 0.3, 0, 0, 2 * kMillisecond)},
    {"corrupt 20%", make(0, 0, 1, 0, 0, 0.2, 0, 0)},
    {"everything", make(0.05, 0.005, 0.1, 0.2, 0.2, 0.1, kMillisecond, 2 * kMillisecond)},
    {"forged", make(0, 0, 1, 0, 0, 0, 0, 0), true},
};

// A second master with another key, to forge packets with.
struct Forger {
    Forger() : link(77, kMasterAddr, kSlaveAddr), tap(link.a()),
               ep(Rig::config({}, Role::kMaster, kSlaveAddr), test_key(0x11), tap, NonceSource(5)) {}
    MemoryLink link;
    Tap tap;
    Endpoint ep;
};

void run_case(const Case& c, std::uint64_t seed) {
    Rig r(seed);
    r.link.set_faults_a_to_b(c.faults);
    r.link.set_faults_b_to_a(c.faults);
    Forger forger;
    double last_applied = -1;
    std::uint64_t last_seq = 0, epoch = 0, applied = 0, losses_seen = 0;
    int quiet = 0;  // cycles since the slave last applied a command
    bool was_lost = false;
    LinkState prev_master = LinkState::kDown;
    double prev_scale = 0;
    for (int t = 0; t < 3000; ++t) {
        if (c.forge && t > 50 && t % 7 == 0 && !r.master_tap.sent.empty()) {
            const Bytes& real = r.master_tap.sent[static_cast<std::size_t>(t) % r.master_tap.sent.size()];
            r.link.inject(true, real.data(), real.size(), PeerAddr{0x0A000063, 5001});  // other host
            r.link.inject(true, real.data(), real.size(), kMasterAddr);                 // replay
            forger.ep.send(r.now, MasterCommand{});
            if (!forger.tap.sent.empty())
                r.link.inject(true, forger.tap.sent.back().data(), kPacketSize, kMasterAddr);
        }
        r.tick();
        const Endpoint& s = r.slave;
        if (s.epoch() != epoch) {  // a new session: sequence numbers and targets start over
            epoch = s.epoch();
            last_seq = 0;
        }
        if (s.fresh()) {
            // In order, within the session, and exactly what the master sent (never corrupted).
            assert_true(s.peer_seq() > last_seq);
            last_seq = s.peer_seq();
            const double target = s.command().finger[0];
            assert_true(target > last_applied);
            assert_true(std::fabs(target * 1000 - std::round(target * 1000)) < 1e-6);
            assert_true(s.command().k_p == 1.0);
            last_applied = target;
            ++applied;
            quiet = 0;
        } else {
            ++quiet;
        }
        // The slave follows only while fresh commands keep coming: never after lost_after quiet
        // cycles, and after a loss only in a newer session.
        if (quiet >= 20) assert_false(r.sd.follow);
        if (r.sd.state == LinkState::kLost) {
            if (!was_lost) ++losses_seen;
            was_lost = true;
        }
        if (r.sd.follow && was_lost) {
            assert_true(r.sd.resync || s.epoch() > 1);
            was_lost = false;
        }
        // The master's force never exceeds full scale and only falls while not up.
        assert_true(r.md.force_scale >= 0.0 && r.md.force_scale <= 1.0);
        if (r.md.state != LinkState::kUp && prev_master != LinkState::kDown)
            assert_true(r.md.force_scale <= prev_scale);
        prev_master = r.md.state;
        prev_scale = r.md.force_scale;
    }
    const LinkCounters& sc = r.slave.counters();
    if (c.faults.corrupt > 0) assert_true(sc.total_drops() > 0);
    if (c.faults.duplicate > 0) assert_true(sc.drops(DropReason::kReplayed) > 0);
    if (c.faults.reorder > 0) assert_true(sc.late.load() > 0);
    if (c.forge) {
        assert_true(sc.drops(DropReason::kWrongPeer) > 0);
        assert_true(sc.drops(DropReason::kUnauthenticated) > 0);
        assert_true(sc.drops(DropReason::kReplayed) + sc.drops(DropReason::kStale) > 0);
        assert_int_equal(r.slave.epoch(), 1);  // forgeries never broke the session
    }
    if (c.faults.burst_start > 0) assert_true(losses_seen > 0 && r.slave.epoch() > 1);
    assert_true(applied > 500);
    print_message("  %-14s seed %llu: applied %llu, drops %llu, late %llu, epochs %llu\n", c.name,
                  static_cast<unsigned long long>(seed), static_cast<unsigned long long>(applied),
                  static_cast<unsigned long long>(sc.total_drops()),
                  static_cast<unsigned long long>(sc.late.load()),
                  static_cast<unsigned long long>(r.slave.epoch()));
}

}  // namespace

static void safety_holds_under_every_fault(void**) {
    for (const Case& c : kCases)
        for (std::uint64_t seed = 1; seed <= 3; ++seed) run_case(c, seed);
}

static void hot_path_does_not_allocate(void**) {
    const char* why = nullptr;
    if (!teleop::test::alloc_counter_start(&why)) fail_msg("allocation counter unavailable: %s", why);
    Rig r(4);
    r.link.set_faults_a_to_b(kCases[7].faults);  // every fault, handshakes and losses included
    r.link.set_faults_b_to_a(kCases[7].faults);
    r.master_tap.recording = false;
    r.slave_tap.recording = false;
    r.run(50);
    const auto before = teleop::test::alloc_counts();
    r.run(2000);
    const auto after = teleop::test::alloc_counts();
    assert_int_equal(after.allocations - before.allocations, 0);
    assert_true(r.slave.counters().fresh.load() > 1000);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(safety_holds_under_every_fault),
        cmocka_unit_test(hot_path_does_not_allocate),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
