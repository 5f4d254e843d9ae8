// Freshness, over the in-memory link in lockstep: replayed handshakes never end or disturb a live
// session (a hello only opens a pending handshake; data under the key of our fresh challenge is
// the proof), junk with the live session id costs no tag check, and a frozen box's first poll
// after the freeze says lost, before anything stale in its socket is used.
#include "tests/support/cmocka.hpp"

#include <vector>

#include "tests/ipc/link/harness.hpp"

using namespace teleop;
using namespace teleop::link;
using namespace teleop::link::test;

namespace {

std::vector<Bytes> of_kind(const std::vector<Bytes>& v, Kind kind) {
    std::vector<Bytes> out;
    for (const Bytes& b : v)
        if (peek_kind(b.data()) == kind) out.push_back(b);
    return out;
}

// Hellos of `n` earlier master processes (same key, their own nonces), as sniffed off the wire.
std::vector<Bytes> hellos_of_earlier_runs(int n) {
    std::vector<Bytes> out;
    for (int i = 0; i < n; ++i) {
        MemoryLink scratch(static_cast<std::uint64_t>(i + 1), kMasterAddr, kSlaveAddr);
        Tap tap(scratch.a());
        Endpoint m(Rig::config({}, Role::kMaster, kSlaveAddr), test_key(0x5A), tap,
                   NonceSource(static_cast<std::uint64_t>(500 + i)));
        m.send(0, MasterCommand{});
        out.push_back(tap.sent.back());
    }
    return out;
}


}  // namespace

// The attack of issue 9: 12 old hellos replayed from the master's address at 5 Hz for 10 s, and
// old acks at the master, against a live session. Not one session ends; then a real master
// restart (same key, new process) still takes over through a proven handshake.
static void replayed_handshakes_never_end_a_live_session(void**) {
    Rig r;
    // Earlier sessions of this pair, so there are acks (and hellos) of this very slave to replay.
    r.run(10);
    for (int s = 0; s < 3; ++s) {
        r.cut(true);
        r.run(30);
        r.cut(false);
        r.run(30);
    }
    assert_int_equal(r.slave.epoch(), 4);
    std::vector<Bytes> hellos = hellos_of_earlier_runs(9);
    for (const Bytes& h : of_kind(r.master_tap.sent, Kind::kHello)) hellos.push_back(h);
    const std::vector<Bytes> acks = of_kind(r.slave_tap.sent, Kind::kHelloAck);
    assert_true(hellos.size() >= 12);
    assert_true(acks.size() >= 3);
    hellos.resize(12);

    const std::uint64_t epoch = r.slave.epoch(), losses = r.slave.counters().losses.load();
    const std::uint64_t answered = r.slave.counters().hellos_answered.load();
    int not_up = 0;
    for (int t = 0; t < 10000; ++t) {  // 10 s
        if (t % 200 == 0) {             // 5 Hz
            const std::size_t k = static_cast<std::size_t>(t / 200);
            r.link.inject(true, hellos[k % hellos.size()].data(), kPacketSize, kMasterAddr);
            r.link.inject(false, acks[k % acks.size()].data(), kPacketSize, kSlaveAddr);
        }
        r.tick();
        if (!r.sd.follow || r.md.state != LinkState::kUp || !r.md.peer_current) ++not_up;
    }
    assert_int_equal(not_up, 0);
    assert_int_equal(r.slave.epoch(), epoch);
    assert_int_equal(r.master.epoch(), epoch);
    assert_int_equal(r.slave.counters().losses.load(), losses);
    assert_int_equal(r.slave.counters().replaced.load(), 0);
    assert_true(r.slave.counters().hellos_answered.load() >= answered + 40);  // each one challenged
    // every old ack refused, and the 50 acks the slave sent to the replayed hellos as well
    assert_int_equal(r.master.counters().drops(DropReason::kStale), 100);

    // A real restart of the master, with the replays still going on.
    Endpoint restarted(Rig::config({}, Role::kMaster, kSlaveAddr), test_key(0x5A), r.link.a(), NonceSource(4321));
    bool saw_lost = false;
    for (int t = 0; t < 400 && !(restarted.established() && r.sd.state == LinkState::kUp && r.slave.epoch() > epoch); ++t) {
        if (t % 200 == 0) r.link.inject(true, hellos[static_cast<std::size_t>(t / 200)].data(), kPacketSize, kMasterAddr);
        r.now += rt::kMillisecond;
        r.link.advance(r.now);
        restarted.poll(r.now);
        r.sd = r.slave.poll(r.now);
        saw_lost |= r.sd.state == LinkState::kLost;
        restarted.send(r.now, MasterCommand{});
        r.slave.send(r.now, SlaveReport{});
    }
    assert_true(restarted.established());
    assert_int_equal(r.sd.state, LinkState::kUp);
    assert_int_equal(r.slave.epoch(), epoch + 1);
    assert_int_equal(r.slave.counters().replaced.load(), 1);  // ended by the proven handshake
    assert_true(saw_lost);                                      // through kLost: a resync, no jump
}

// Junk from the peer's own address carrying the live session id, mixed with the real packet:
// the real one is applied in the same poll, and only it costs a tag check (the window is judged
// first: duplicates, too old, too far ahead).
static void junk_with_the_session_id_costs_no_tag_check(void**) {
    Rig r;
    r.run(100);
    r.sd = r.slave.poll(r.now);  // take in the packet in flight: the slave has seen every one sent
    const std::vector<Bytes> sent = of_kind(r.master_tap.sent, Kind::kData);
    const std::uint64_t highest = peek_seq(sent.back().data());
    assert_int_equal(r.slave.peer_seq(), highest);
    const std::uint64_t macs = r.slave.counters().mac_checks.load();
    for (int i = 0; i < 60; ++i) {
        Bytes j = sent[sent.size() - 1 - static_cast<std::size_t>(i % 60)];  // seen already
        if (i % 3 == 1) j[16 + 7] = 0x40;                                      // far ahead
        if (i % 3 == 2) j = sent[static_cast<std::size_t>(i % 5)];             // older than the window
        j[150] ^= 0x5A;
        r.link.inject(true, j.data(), kPacketSize, kMasterAddr);
    }
    r.master.send(r.now, r.command);  // the real packet, queued behind the 60
    r.now += rt::kMillisecond;
    r.link.advance(r.now);
    r.sd = r.slave.poll(r.now);
    assert_true(r.slave.fresh());
    assert_int_equal(r.slave.peer_seq(), highest + 1);
    assert_int_equal(r.slave.counters().mac_checks.load() - macs, 1);
    assert_int_equal(r.slave.counters().drops(DropReason::kReplayed) + r.slave.counters().drops(DropReason::kStale), 60);
}

// The master frozen for 2 s (SIGSTOP): its first poll after the freeze says lost, from the gap
// alone, and renders nothing from the reports waiting in its socket.
static void frozen_master_sees_the_gap_at_once(void**) {
    Rig r;
    r.run(100);
    assert_true(r.md.peer_current);
    for (int t = 0; t < 2000; ++t) {  // only the slave runs
        r.now += rt::kMillisecond;
        r.link.advance(r.now);
        r.sd = r.slave.poll(r.now);
        r.slave.send(r.now, r.report);
    }
    assert_int_equal(r.sd.state, LinkState::kLost);  // the slave noticed, by its own rule
    r.now += rt::kMillisecond;
    r.link.advance(r.now);
    r.md = r.master.poll(r.now);
    assert_int_equal(r.md.state, LinkState::kLost);
    assert_false(r.md.peer_current);
    assert_true(r.md.force_scale == 0.0);
    assert_false(r.master.fresh());
    assert_int_equal(r.master.counters().losses_gap.load(), 1);
}

// The slave frozen for 2 s: its first poll after the freeze says lost and takes none of the
// commands that waited in its socket; then a new session starts (resync) as after any loss.
static void frozen_slave_applies_nothing_stale(void**) {
    Rig r;
    r.run(100);
    const MasterCommand before = r.slave.command();
    for (int t = 0; t < 2000; ++t) {  // only the master runs; the first 20 ms of commands queue up
        r.now += rt::kMillisecond;
        r.link.advance(r.now);
        r.md = r.master.poll(r.now);
        r.command.finger[0] += 1e-3;
        r.master.send(r.now, r.command);
    }
    r.now += rt::kMillisecond;
    r.link.advance(r.now);
    r.sd = r.slave.poll(r.now);
    assert_int_equal(r.sd.state, LinkState::kLost);
    assert_false(r.sd.follow);
    assert_false(r.slave.fresh());
    assert_true(r.slave.command().finger[0] == before.finger[0]);  // nothing stale taken
    assert_int_equal(r.slave.counters().losses_gap.load(), 1);
    bool resync = false;
    for (int i = 0; i < 50; ++i) {
        r.tick();
        resync |= r.sd.resync;
    }
    assert_true(resync);
    assert_int_equal(r.sd.state, LinkState::kUp);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(replayed_handshakes_never_end_a_live_session),
        cmocka_unit_test(junk_with_the_session_id_costs_no_tag_check),
        cmocka_unit_test(frozen_master_sees_the_gap_at_once),
        cmocka_unit_test(frozen_slave_applies_nothing_stale),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
