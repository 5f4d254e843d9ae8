// Handshake, every drop reason, and no resume without a fresh handshake, over the in-memory link.
#include "tests/support/cmocka.hpp"

#include <random>

#include "ipc/link/drop_log.hpp"
#include "tests/ipc/link/harness.hpp"

using namespace teleop::link;
using namespace teleop::link::test;

namespace {

Bytes last_of(const std::vector<Bytes>& v, Kind kind) {
    for (auto it = v.rbegin(); it != v.rend(); ++it)
        if (peek_kind(it->data()) == kind) return *it;
    fail_msg("no packet of that kind was sent");
    return {};
}

// Injects one datagram at the slave (to_b) or master and polls that side once, without sending.
void deliver(Rig& r, bool to_slave, const Bytes& b, PeerAddr from) {
    r.link.inject(to_slave, b.data(), b.size(), from);
    if (to_slave) r.sd = r.slave.poll(r.now);
    else r.md = r.master.poll(r.now);
}

std::vector<std::string> drop_lines(const std::vector<std::string>& lines) {
    std::vector<std::string> out;
    for (const std::string& l : lines)
        if (l.find("link: dropped") == 0) out.push_back(l);
    return out;
}

}  // namespace

static void handshake_brings_both_up(void**) {
    Rig r;
    assert_false(r.master.established());
    assert_int_equal(r.md.state, LinkState::kDown);
    bool master_resync = false, slave_resync = false;
    for (int i = 0; i < 10; ++i) {
        r.tick();
        master_resync |= r.md.resync;
        slave_resync |= r.sd.resync;
    }
    assert_true(r.master.established());
    assert_true(r.slave.established());
    assert_int_equal(r.master.epoch(), 1);
    assert_int_equal(r.slave.epoch(), 1);
    assert_true(r.sd.follow);
    assert_int_equal(r.md.state, LinkState::kUp);
    assert_true(master_resync && slave_resync);
    assert_int_equal(r.master.counters().hellos_sent.load(), 1);
    assert_int_equal(r.slave.counters().acks_sent.load(), 1);
    assert_int_equal(r.master.counters().total_drops() + r.slave.counters().total_drops(), 0);
    // The slave applies the newest command: the one the master sent in the previous tick.
    assert_true(r.slave.fresh());
    assert_true(r.slave.command().finger[0] == static_cast<double>(r.ticks - 2) * 1e-3);
    assert_true(r.master.report().angle[0] == static_cast<double>(r.ticks - 2));
}

static void lost_hello_and_ack_are_retried(void**) {
    EndpointConfig c;
    c.hello_every = 5;
    Rig r(3, c);
    LinkFaults all;
    all.loss = 1.0;
    r.link.set_faults_a_to_b(all);
    r.run(12);  // hellos at ticks 0, 5, 10 all lost
    assert_int_equal(r.master.counters().hellos_sent.load(), 3);
    r.link.set_faults_a_to_b({});
    r.link.set_faults_b_to_a(all);
    r.run(6);  // the hello arrives, the ack is lost; the repeated hello gets the same ack again
    assert_false(r.master.established());
    assert_true(r.slave.counters().acks_sent.load() >= 1);
    r.link.set_faults_b_to_a({});
    r.run(12);
    assert_true(r.master.established() && r.slave.established());
    assert_int_equal(r.master.epoch(), 1);
    assert_int_equal(r.slave.counters().drops(DropReason::kReplayed), 0);
}

static void every_drop_reason_is_counted(void**) {
    Rig r;
    r.run(10);
    const Bytes early_cmd = last_of(r.master_tap.sent, Kind::kData);
    r.run(80);  // beyond the 64-packet window
    const Bytes cmd = last_of(r.master_tap.sent, Kind::kData);
    const Bytes hello = last_of(r.master_tap.sent, Kind::kHello);
    const Bytes ack = last_of(r.slave_tap.sent, Kind::kHelloAck);
    r.sd = r.slave.poll(r.now);  // take in the packets still in flight, so only injections remain
    r.md = r.master.poll(r.now);
    const LinkCounters& sc = r.slave.counters();
    const LinkCounters& mc = r.master.counters();
    const MasterCommand applied = r.slave.command();
    const std::uint64_t fresh = sc.fresh.load();

    deliver(r, true, cmd, PeerAddr{0x0A000009, 5001});
    assert_int_equal(sc.drops(DropReason::kWrongPeer), 1);
    deliver(r, true, cmd, PeerAddr{kMasterAddr.ip, 5009});  // same host, other port
    assert_int_equal(sc.drops(DropReason::kWrongPeer), 2);

    Bytes m = cmd;
    r.link.inject(true, m.data(), 40, kMasterAddr);
    r.sd = r.slave.poll(r.now);
    assert_int_equal(sc.drops(DropReason::kMalformed), 1);

    m = cmd;
    m[2] = kVersion + 1;
    deliver(r, true, m, kMasterAddr);
    assert_int_equal(sc.drops(DropReason::kWrongVersion), 1);

    deliver(r, true, last_of(r.slave_tap.sent, Kind::kData), kMasterAddr);  // reflected
    assert_int_equal(sc.drops(DropReason::kWrongRole), 1);
    deliver(r, false, hello, kSlaveAddr);  // a hello claiming to come from the slave's side
    assert_int_equal(mc.drops(DropReason::kWrongRole), 1);

    m = cmd;
    m[16] += 1;   // the next seq, so it passes the window and reaches the tag
    m[100] ^= 1;  // k_p changed in flight
    deliver(r, true, m, kMasterAddr);
    assert_int_equal(sc.drops(DropReason::kUnauthenticated), 1);

    deliver(r, true, cmd, kMasterAddr);  // the same packet a second time
    assert_int_equal(sc.drops(DropReason::kReplayed), 1);
    deliver(r, true, early_cmd, kMasterAddr);
    assert_int_equal(sc.drops(DropReason::kStale), 1);

    deliver(r, true, hello, kMasterAddr);  // the hello of the running session
    assert_int_equal(sc.drops(DropReason::kReplayed), 2);
    deliver(r, false, ack, kSlaveAddr);  // an ack while established
    assert_int_equal(mc.drops(DropReason::kStale), 1);

    m = cmd;
    m[8] ^= 0xFF;  // another session's id
    deliver(r, true, m, kMasterAddr);
    assert_int_equal(sc.drops(DropReason::kNoSession), 1);

    // Nothing of it was applied or disturbed the session.
    assert_int_equal(sc.fresh.load(), fresh);
    assert_memory_equal(&applied.finger, &r.slave.command().finger, sizeof applied.finger);
    assert_true(r.slave.established() && r.master.established());
    assert_int_equal(r.slave.epoch(), 1);
    r.run(3);
    assert_true(r.sd.follow);
    assert_int_equal(sc.total_drops(), 10);
    assert_int_equal(mc.total_drops(), 2);
}

static void forged_with_another_key_is_unauthenticated(void**) {
    Rig r;
    r.run(10);
    // A complete second master with a different key, sending from the real master's address.
    MemoryLink other(9, kMasterAddr, kSlaveAddr);
    Tap tap(other.a());
    EndpointConfig c;
    c.role = Role::kMaster;
    c.peer = kSlaveAddr;
    Endpoint forger(c, test_key(0x77), tap, NonceSource(99));
    forger.send(r.now, MasterCommand{});
    deliver(r, true, tap.sent.back(), kMasterAddr);  // its hello
    assert_int_equal(r.slave.counters().drops(DropReason::kUnauthenticated), 1);
    assert_true(r.slave.established());
}

static void link_loss_needs_fresh_handshake(void**) {
    Rig r;
    r.run(10);
    const Bytes old_cmd = last_of(r.master_tap.sent, Kind::kData);
    const Bytes old_report = last_of(r.slave_tap.sent, Kind::kData);
    const Bytes old_hello = last_of(r.master_tap.sent, Kind::kHello);
    LinkFaults all;
    all.loss = 1.0;
    r.link.set_faults_a_to_b(all);
    r.link.set_faults_b_to_a(all);
    int lost_at = -1;
    for (int i = 1; i <= 30; ++i) {
        r.tick();
        if (lost_at < 0 && r.sd.state == LinkState::kLost) lost_at = i;
    }
    // The packet sent in the tick before the cut arrives in the first cut tick (zero delay), so
    // ticks 2..21 are the 20 empty cycles.
    assert_int_equal(lost_at, 21);
    assert_int_equal(r.md.state, LinkState::kLost);
    assert_false(r.sd.follow);
    assert_true(r.md.force_scale < 1.0);
    // The old session's packets are now worthless, even though they are authentic.
    deliver(r, true, old_cmd, kMasterAddr);
    deliver(r, false, old_report, kSlaveAddr);
    assert_int_equal(r.slave.counters().drops(DropReason::kNoSession), 1);
    assert_int_equal(r.master.counters().drops(DropReason::kNoSession), 1);
    // Nor does the old hello start anything: it is answered (a challenge), and stays pending for
    // want of data under the key of that challenge.
    const std::uint64_t answered = r.slave.counters().hellos_answered.load();
    deliver(r, true, old_hello, kMasterAddr);
    assert_int_equal(r.slave.counters().hellos_answered.load(), answered + 1);
    assert_int_equal(r.sd.state, LinkState::kLost);
    assert_int_equal(r.slave.epoch(), 1);

    r.link.set_faults_a_to_b({});
    r.link.set_faults_b_to_a({});
    bool resync = false;
    for (int i = 0; i < 30; ++i) {
        r.tick();
        resync |= r.sd.resync;
    }
    assert_int_equal(r.sd.state, LinkState::kUp);
    assert_int_equal(r.md.state, LinkState::kUp);
    assert_int_equal(r.slave.epoch(), 2);
    assert_int_equal(r.master.epoch(), 2);
    assert_true(resync);
    assert_int_equal(r.master.counters().losses.load(), 1);
    assert_int_equal(r.slave.counters().losses.load(), 1);
}

// One direction down: the slave loses its commands; it stops reporting, so the master loses too,
// and both come back through a new session.
static void one_way_loss_brings_both_down(void**) {
    Rig r;
    r.run(10);
    LinkFaults all;
    all.loss = 1.0;
    r.link.set_faults_a_to_b(all);
    r.run(20);  // the packet in flight at the cut still arrives in the first tick
    assert_int_equal(r.sd.state, LinkState::kUp);
    r.run(1);
    assert_int_equal(r.sd.state, LinkState::kLost);
    r.run(20);
    assert_int_equal(r.md.state, LinkState::kLost);
    r.link.set_faults_a_to_b({});
    r.run(30);
    assert_int_equal(r.sd.state, LinkState::kUp);
    assert_int_equal(r.slave.epoch(), 2);
}

// A master that restarts (new endpoint, same key) takes over with a fresh handshake; the slave
// passes through kLost first, so it re-references instead of jumping.
static void master_restart_is_a_new_session(void**) {
    Rig r;
    r.run(10);
    EndpointConfig c;
    c.role = Role::kMaster;
    c.peer = kSlaveAddr;
    Endpoint fresh_master(c, test_key(0x5A), r.link.a(), NonceSource(1234));
    bool saw_lost = false;
    for (int i = 0; i < 10; ++i) {
        r.now += teleop::rt::kMillisecond;
        r.link.advance(r.now);
        fresh_master.poll(r.now);
        r.sd = r.slave.poll(r.now);
        saw_lost |= r.sd.state == LinkState::kLost;
        fresh_master.send(r.now, MasterCommand{});
        r.slave.send(r.now, SlaveReport{});
    }
    assert_true(saw_lost);
    assert_true(fresh_master.established());
    assert_int_equal(r.slave.epoch(), 2);
    assert_int_equal(r.sd.state, LinkState::kUp);
}

// Random datagrams from the peer's own address, some with a valid-looking header: every one is
// dropped and counted, nothing is applied, the session survives.
static void random_datagrams_never_apply(void**) {
    Rig r(12);
    r.run(10);
    std::mt19937_64 rng(99);
    const Bytes real = last_of(r.master_tap.sent, Kind::kData);
    const std::uint64_t drops = r.slave.counters().total_drops();
    std::uint8_t buf[400];
    for (int i = 0; i < 5000; ++i) {
        const std::size_t len = i % 3 == 0 ? kPacketSize : rng() % sizeof buf;
        for (std::size_t k = 0; k < len; ++k) buf[k] = static_cast<std::uint8_t>(rng());
        if (i % 2 == 0 && len >= kHeaderSize) std::memcpy(buf, real.data(), 8 + (rng() % 40));
        r.link.inject(true, buf, len, kMasterAddr);
        if (i % 40 == 39) {  // a real cycle among the garbage: at most 64 datagrams per poll
            r.tick();
            assert_true(r.slave.fresh());
            assert_true(r.slave.command().finger[0] == static_cast<double>(r.ticks - 2) * 1e-3);
            assert_true(r.slave.command().k_p == 1.0);
        }
    }
    r.run(100);  // drains the rest
    assert_int_equal(r.slave.counters().total_drops() - drops, 5000);
    // Random sequence numbers fall outside the window: judged before the tag, no HMAC spent on them.
    assert_true(r.slave.counters().drops(DropReason::kStale) > 0);
    assert_true(r.slave.counters().drops(DropReason::kMalformed) > 0);
    assert_true(r.slave.established());
    assert_int_equal(r.slave.epoch(), 1);
}

static void drop_reporter_is_rate_limited(void**) {
    Rig r;
    r.run(10);
    const Bytes cmd = last_of(r.master_tap.sent, Kind::kData);
    DropReporter rep(teleop::rt::kSecond);
    // the first poll carries the life events (session up, safe state left) and no drop line
    assert_true(drop_lines(rep.poll(r.slave.counters(), 0)).empty());
    for (int i = 0; i < 5; ++i) deliver(r, true, cmd, PeerAddr{0x7F000001, 4000});
    auto lines = drop_lines(rep.poll(r.slave.counters(), 0));
    assert_int_equal(lines.size(), 1);
    assert_string_equal(lines[0].c_str(),
                        "link: dropped 5 packet(s): wrong_peer, last from 127.0.0.1:4000 (5 in total)");
    deliver(r, true, cmd, PeerAddr{0x7F000001, 4000});
    assert_true(drop_lines(rep.poll(r.slave.counters(), teleop::rt::kSecond / 2)).empty());  // within the period
    lines = drop_lines(rep.poll(r.slave.counters(), teleop::rt::kSecond));
    assert_int_equal(lines.size(), 1);
    assert_true(lines[0].find("dropped 1 packet(s): wrong_peer") != std::string::npos);
    deliver(r, true, cmd, kMasterAddr);
    lines = drop_lines(rep.poll(r.slave.counters(), teleop::rt::kSecond));  // another reason has its own budget
    assert_int_equal(lines.size(), 1);
    assert_true(lines[0].find("replayed") != std::string::npos);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(handshake_brings_both_up),
        cmocka_unit_test(lost_hello_and_ack_are_retried),
        cmocka_unit_test(every_drop_reason_is_counted),
        cmocka_unit_test(forged_with_another_key_is_unauthenticated),
        cmocka_unit_test(link_loss_needs_fresh_handshake),
        cmocka_unit_test(one_way_loss_brings_both_down),
        cmocka_unit_test(master_restart_is_a_new_session),
        cmocka_unit_test(random_datagrams_never_apply),
        cmocka_unit_test(drop_reporter_is_rate_limited),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
