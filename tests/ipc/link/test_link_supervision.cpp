// Supervision as libfranka: success rate over 100 cycles, lost after 20, RTT statistics, and the
// safety gate and force ramp the applications act on.
#include "tests/support/cmocka.hpp"

#include "tests/ipc/link/harness.hpp"

using namespace teleop::link;
using namespace teleop::link::test;
using teleop::rt::kMillisecond;
using teleop::rt::kMicrosecond;

static void success_rate_over_last_100(void**) {
    Supervision s;
    assert_false(s.rated());              // never up: no rate, and never a reassuring 1.000
    assert_true(s.success_rate() == 0.0);
    for (int i = 0; i < 10; ++i) s.end_cycle(i % 2 == 0);
    assert_true(s.success_rate() == 0.5);  // 5 of 10 so far
    for (int i = 0; i < 100; ++i) s.end_cycle(i % 4 != 0);
    assert_true(s.success_rate() == 0.75);  // only the last 100 count
    for (int i = 0; i < 100; ++i) s.end_cycle(true);
    assert_true(s.success_rate() == 1.0);
    assert_int_equal(s.cycles(), 210);
    assert_int_equal(s.missed_cycles(), 5 + 25);
}

static void lost_after_consecutive_misses(void**) {
    Supervision s;  // default 20, as libfranka
    for (int i = 0; i < 19; ++i) s.end_cycle(false);
    assert_false(s.lost());
    s.end_cycle(true);  // one packet resets the count
    for (int i = 0; i < 19; ++i) s.end_cycle(false);
    assert_false(s.lost());
    s.end_cycle(false);
    assert_true(s.lost());
    assert_int_equal(s.consecutive_missing(), 20);
    assert_int_equal(s.max_consecutive_missing(), 20);
    Supervision t(3);
    t.end_cycle(false);
    t.end_cycle(false);
    assert_false(t.lost());
    t.end_cycle(false);
    assert_true(t.lost());
    t.reset();
    assert_false(t.lost());
    assert_int_equal(t.lost_after(), 3);
}

static void rtt_statistics(void**) {
    RttStats r;
    assert_int_equal(r.quantile(0.5), 0);
    for (int i = 1; i <= 100; ++i) r.add(i * 10 * kMicrosecond);  // 10 µs .. 1 ms
    assert_int_equal(r.count(), 100);
    assert_int_equal(r.min(), 10 * kMicrosecond);
    assert_int_equal(r.max(), 1000 * kMicrosecond);
    assert_int_equal(r.mean(), 505 * kMicrosecond);
    assert_int_equal(r.last(), 1000 * kMicrosecond);
    // 10 µs bins: the median sample is 500 µs, in bin [500, 510)
    assert_int_equal(r.quantile(0.5), 510 * kMicrosecond);
    assert_int_equal(r.quantile(1.0), 1000 * kMicrosecond);
    r.add(50 * kMillisecond);  // overflow bin
    assert_int_equal(r.quantile(1.0), 50 * kMillisecond);
    r.add(-5);
    assert_int_equal(r.min(), 0);
}

// With 2 ms each way and 1 ms ticks, the round trip as the loops see it is exactly 4 ms.
// 200 ticks with `each_way` of delay in both directions; every round trip both ends measured is
// exactly `rtt`.
static void expect_round_trip(Rig& r, teleop::rt::Nanos each_way, teleop::rt::Nanos rtt) {
    LinkFaults d;
    d.delay = each_way;
    r.link.set_faults_a_to_b(d);
    r.link.set_faults_b_to_a(d);
    r.run(200);
    const RttStats& m = r.master.supervision().rtt();
    const RttStats& s = r.slave.supervision().rtt();
    assert_true(m.count() > 180 && s.count() > 180);
    assert_int_equal(m.min(), rtt);
    assert_int_equal(m.max(), rtt);
    assert_int_equal(s.min(), rtt);
    assert_int_equal(s.max(), rtt);
}

static void rtt_measured_through_the_link(void**) {
    Rig r;
    expect_round_trip(r, 2 * kMillisecond, 4 * kMillisecond);
    // The first cycles of a session wait for the peer's first data (one round trip): they are
    // not misses, and every cycle after has its packet.
    assert_true(r.master.supervision().success_rate() == 1.0);
    assert_int_equal(r.master.supervision().missed_cycles(), 0);
}

// The round trip is the datagrams', not the loops': 1.5 ms each way with 1 ms ticks is 3 ms (the
// slave held each command 0.5 ms, from its arrival to its next tick's send), where counting the
// loops' ticks gave 4 ms; the peer's clock (the same virtual clock) is 0 ahead.
static void rtt_is_the_network_round_trip(void**) {
    Rig r;
    expect_round_trip(r, 1500 * kMicrosecond, 3 * kMillisecond);
    assert_int_equal(r.master.peer_clock_offset(), 0);
    assert_int_equal(r.slave.peer_clock_offset(), 0);
}

// A constant delay is not a loss: the peer's packets still arrive every cycle. With lost_after
// 20 (20 ms) and 15 ms each way (a 30 ms round trip) the session comes up once and stays up; the
// master's first report of a session can only come a round trip after the hello-ack, and the loss
// window counted from the ack lost every session after 20 cycles, before that report arrived
// (the link flapped, the master never became ready: the experiment's delay sweep).
static void a_round_trip_longer_than_the_loss_window_keeps_the_session(void**) {
    Rig r;
    LinkFaults d;
    d.delay = 15 * kMillisecond;
    r.link.set_faults_a_to_b(d);
    r.link.set_faults_b_to_a(d);
    r.run(600);
    assert_true(r.master.established() && r.slave.established());
    assert_int_equal(r.master.counters().sessions.load(), 1);
    assert_int_equal(r.master.counters().losses.load(), 0);
    assert_int_equal(r.slave.counters().losses.load(), 0);
    assert_true(r.md.peer_current && r.master.fresh());
    assert_int_equal(r.master.supervision().rtt().min(), 30 * kMillisecond);
    // a blackout is still a loss after lost_after cycles, on the master as before
    r.cut(true);
    int ticks = 0;
    while (r.master.established() && ticks < 100) {
        r.tick();
        ++ticks;
    }
    assert_false(r.master.established());
    assert_true(ticks <= 20 + 15 + 1);  // the packets already on the wire (15 ms), then 20 cycles
}

static void loss_statistics_through_the_link(void**) {
    Rig r(11);
    r.run(20);
    LinkFaults f;
    f.loss = 0.25;
    r.link.set_faults_a_to_b(f);
    r.run(2000);
    const Supervision& s = r.slave.supervision();
    const LinkFaultStats& ls = r.link.stats_a_to_b();
    assert_true(r.slave.established());  // 25 % independent loss never gives 20 in a row here
    // Every lost datagram is one missing sequence number, except the tail not yet followed by a
    // newer packet, and one missed cycle.
    assert_true(s.packets_missing() <= ls.lost && s.packets_missing() + 20 >= ls.lost);
    assert_true(s.missed_cycles() <= ls.lost && s.missed_cycles() + 20 >= ls.lost);
    assert_true(s.success_rate() > 0.55 && s.success_rate() < 0.95);
}

static void gate_state_machine(void**) {
    SafetyGate g(10 * kMillisecond);
    SafetyDecision d = g.update(0, false, false, 0);
    assert_int_equal(d.state, LinkState::kDown);
    assert_false(d.follow);
    d = g.update(kMillisecond, true, false, 1);
    assert_int_equal(d.state, LinkState::kUp);
    assert_true(d.follow && d.resync);
    d = g.update(2 * kMillisecond, true, false, 1);
    assert_false(d.resync);
    d = g.update(3 * kMillisecond, true, true, 1);  // lost
    assert_int_equal(d.state, LinkState::kLost);
    assert_false(d.follow);
    // The same epoch never brings it back, even if the endpoint looked established again.
    d = g.update(4 * kMillisecond, true, false, 1);
    assert_int_equal(d.state, LinkState::kLost);
    d = g.update(5 * kMillisecond, true, false, 2);
    assert_int_equal(d.state, LinkState::kUp);
    assert_true(d.resync);
    // An epoch change while up is a loss first.
    d = g.update(6 * kMillisecond, true, false, 3);
    assert_int_equal(d.state, LinkState::kLost);
    assert_int_equal(g.losses(), 2);
}

static void force_ramps_down_and_up(void**) {
    ForceRamp r(100 * kMillisecond);
    r.reset(1.0);
    assert_true(r.step(0, false) == 1.0);
    assert_true(r.step(50 * kMillisecond, false) == 0.5);
    assert_true(r.step(100 * kMillisecond, false) == 0.0);
    assert_true(r.step(200 * kMillisecond, false) == 0.0);
    assert_true(r.step(225 * kMillisecond, true) == 0.25);
    assert_true(r.step(400 * kMillisecond, true) == 1.0);
    assert_true(r.step(300 * kMillisecond, true) == 1.0);  // time going back does not move it
}

// The master's force scale on loss: monotone down to zero within ramp_time after the loss.
static void master_ramps_to_zero_on_loss(void**) {
    EndpointConfig c;
    c.ramp_time = 50 * kMillisecond;
    Rig r(5, c);
    r.run(200);
    assert_true(r.md.force_scale == 1.0);
    LinkFaults all;
    all.loss = 1.0;
    r.link.set_faults_b_to_a(all);
    double last = 1.0;
    int lost_tick = -1;
    for (int i = 0; i < 100; ++i) {
        r.tick();
        assert_true(r.md.force_scale <= last);
        last = r.md.force_scale;
        if (lost_tick < 0 && r.md.state == LinkState::kLost) lost_tick = i;
        if (lost_tick >= 0 && i >= lost_tick + 50) assert_true(r.md.force_scale == 0.0);
    }
    assert_true(lost_tick >= 19 && lost_tick <= 21);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(success_rate_over_last_100),
        cmocka_unit_test(lost_after_consecutive_misses),
        cmocka_unit_test(rtt_statistics),
        cmocka_unit_test(rtt_measured_through_the_link),
        cmocka_unit_test(rtt_is_the_network_round_trip),
        cmocka_unit_test(a_round_trip_longer_than_the_loss_window_keeps_the_session),
        cmocka_unit_test(loss_statistics_through_the_link),
        cmocka_unit_test(gate_state_machine),
        cmocka_unit_test(force_ramps_down_and_up),
        cmocka_unit_test(master_ramps_to_zero_on_loss),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
