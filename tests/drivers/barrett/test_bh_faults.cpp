// Bad input and faults on the emulated bus: wrong DLC, unknown property, unknown node, other
// nodes' traffic, garbage payloads (counted and dropped, readings intact); missing replies -> fault
// after N ticks and the safe state; bus-off -> clear error and safe state; duplicates and delays.
#include <cmath>
#include <cstring>
#include <random>
#include <string>

#include "drivers/barrett/puck.hpp"
#include "tests/drivers/barrett/bh_fixture.hpp"
#include "tests/support/objects_file.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;
using namespace teleop::barrett;
using bh_test::Rig;

namespace {
can::Frame mk(std::uint32_t id, std::initializer_list<int> bytes) {
    can::Frame f;
    f.id = id;
    f.dlc = static_cast<std::uint8_t>(bytes.size());
    int i = 0;
    for (int b : bytes) f.data[i++] = static_cast<std::uint8_t>(b);
    return f;
}

void started(Rig& r, rt::Nanos& t) {
    assert_string_equal(r.driver.start().c_str(), "");
    t = r.bus.now();
    for (int i = 0; i < 10; ++i) r.tick(t += rt::kMillisecond);
}

void readings_match_truth(Rig& r) {
    for (int d = 0; d < 4; ++d) assert_true(std::abs(r.driver.digit(d).angle - r.hand.truth(d).angle) < 0.01);
}
}  // namespace

static void malformed_and_foreign_frames(void**) {
    Rig r;
    can::EmuPort intruder(r.bus);
    rt::Nanos t;
    started(r, t);
    for (int d = 0; d < 3; ++d) r.driver.set_target(d, 0.6);
    const HandCounters c0 = r.driver.counters();
    // one burst every 5th tick: a bus this busy would otherwise push the hand's replies late
    for (int i = 0; i < 400; ++i) {
        if (i % 5 != 0) {
            r.tick(t += rt::kMillisecond);
            continue;
        }
        intruder.send(mk(0x563, {0x81, 0x00, 0x00, 0x00}));        // position reply, DLC 4
        intruder.send(mk(0x566, {0x99, 0x00, 0x00}));              // SG reply, DLC 3
        intruder.send(mk(0x586, {0x88, 0x00, 0x03, 0x00}));        // reply for MODE: not asked
        intruder.send(mk(0x666, {0x99, 0x00, 0x00, 0x08}));        // from node 19: not ours
        intruder.send(mk(0x466, {0x99, 0x00, 0x00, 0x08}));        // WAM puck 3
        intruder.send(mk(0x540, {0x01, 0x02}));                    // safety-board broadcast
        intruder.send(mk(0x5A6, {0x19, 0x00, 0x00, 0x08}));        // reply without the set bit
        intruder.send(mk(0x5A6, {0x99, 0x07, 0x00, 0x08}));        // non-zero pad
        intruder.send(mk(0x001, {0x05}));                          // another host's request: filtered
        r.tick(t += rt::kMillisecond);
    }
    const HandCounters& c = r.driver.counters();
    assert_int_equal(c.rx_bad_dlc - c0.rx_bad_dlc, 160);
    // 80 MODE replies, plus the pucks' own answers to 0x540 (group 0, byte 0x01 = GET ROLE) x 4
    assert_int_equal(c.rx_unknown_property - c0.rx_unknown_property, 400);
    assert_int_equal(c.rx_unknown_node - c0.rx_unknown_node, 240);
    assert_int_equal(c.rx_garbage - c0.rx_garbage, 160);
    assert_int_equal(r.host.counters().rx_filtered, 80);
    // bursts of 9 extra frames push some replies past their tick: counted, never a fault
    assert_int_equal(r.driver.state(), HandState::kStreaming);
    for (int d = 0; d < 4; ++d) assert_int_equal(r.driver.digit(d).fault, DigitFault::kNone);
    readings_match_truth(r);
    assert_true(std::abs(r.hand.truth(0).angle - 0.6) < 0.01);
}

static void garbage_payloads(void**) {
    Rig r;
    can::EmuPort intruder(r.bus);
    rt::Nanos t;
    started(r, t);
    std::mt19937_64 rng(42);
    int sent = 0;
    for (int i = 0; i < 2000; ++i) {
        r.tick(t += rt::kMillisecond);
        can::Frame f;
        f.id = static_cast<std::uint32_t>(0x400 + rng() % 0x400);  // replies/groups only: no puck commands
        if ((f.id & 0x1F) == 5 || (f.id & 0x1F) == 0 || (f.id & 0x1F) == 13) f.id ^= 0x2;
        f.dlc = static_cast<std::uint8_t>(rng() % 9);
        for (auto& b : f.data) b = static_cast<std::uint8_t>(rng());
        const IdFields id = split_id(f.id);
        // a well-formed position reply from one of our pucks is indistinguishable from the real one
        if (id.to == kGroupPosition && id.from >= 11 && id.from <= 14 && (f.dlc == 3 || f.dlc == 6)) continue;
        if (id.to == kGroupReply && id.from >= 11 && id.from <= 14 && f.dlc == 4 && f.data[0] == 0x99 && f.data[1] == 0) continue;
        if (intruder.send(f) == can::TxStatus::kOk) ++sent;
    }
    for (int i = 0; i < 5; ++i) r.tick(t += rt::kMillisecond);
    const HandCounters& c = r.driver.counters();
    const std::uint64_t counted = c.rx_bad_dlc + c.rx_unknown_node + c.rx_unknown_property +
                                  c.rx_garbage + c.rx_foreign + r.host.counters().rx_filtered;
    print_message("%d garbage frames sent, %llu counted\n", sent, static_cast<unsigned long long>(counted));
    assert_true(sent > 1500);
    assert_int_equal(counted, sent);
    for (int d = 0; d < 4; ++d) assert_int_equal(c.missed[d], 0);
    assert_int_equal(r.driver.state(), HandState::kStreaming);
    readings_match_truth(r);
}

static void missing_replies_fault_after_n_ticks(void**) {
    HandConfig dc;
    dc.miss_limit = 10;
    Rig r({}, dc);
    rt::Nanos t;
    started(r, t);
    for (int i = 0; i < 300; ++i) {
        for (int d = 0; d < 4; ++d) r.driver.set_target(d, 0.5);
        r.tick(t += rt::kMillisecond);
    }
    // F2 (puck 12) falls silent: drop everything it sends
    can::FaultRule drop;
    drop.kind = can::FaultRule::Kind::kDrop;
    drop.id = 12 << 5;
    drop.mask = 0x3E0;
    r.bus.add_fault(drop);
    int fault_tick = -1;
    for (int i = 0; i < 40; ++i) {
        r.tick(t += rt::kMillisecond);
        if (fault_tick < 0 && r.driver.state() == HandState::kFault) fault_tick = i;
    }
    print_message("fault at tick %d after the puck fell silent: %s\n", fault_tick, r.driver.fault_reason());
    assert_true(fault_tick >= dc.miss_limit - 1 && fault_tick <= dc.miss_limit + 1);
    assert_int_equal(r.driver.digit(1).fault, DigitFault::kMissedReplies);
    assert_true(std::strstr(r.driver.fault_reason(), "F2") != nullptr);
    assert_int_equal(r.driver.digit(0).fault, DigitFault::kNone);
    assert_true(r.driver.counters().missed[1] >= 10);
    // safe state: the lost puck idles, the others hold where they are and ignore new targets
    assert_int_equal(r.hand.puck(1)->mode(), Mode::kIdle);
    const double held = r.hand.truth(0).angle;
    for (int i = 0; i < 300; ++i) {
        r.driver.set_target(0, 1.2);
        r.tick(t += rt::kMillisecond);
    }
    assert_true(std::abs(r.hand.truth(0).angle - held) < 0.005);
    assert_int_equal(r.hand.puck(0)->mode(), Mode::kPid);
    assert_int_equal(r.driver.state(), HandState::kFault);
}

// A puck reset mid-run (docs/faults.md): F2's puck is sent back to its monitor firmware (SET
// STAT = 0 from another node, as a brown-out or a stray host would leave it). It stops answering
// the position group and the driver's set-points: the driver must fault that digit within
// miss_limit ticks, never take the monitor's silence or state for a reading, and hold the others.
static void puck_reset_mid_run_faults_that_digit(void**) {
    HandConfig dc;
    dc.miss_limit = 10;
    Rig r({}, dc);
    can::EmuPort intruder(r.bus);
    rt::Nanos t;
    started(r, t);
    for (int i = 0; i < 300; ++i) {
        for (int d = 0; d < 4; ++d) r.driver.set_target(d, 0.5);
        r.tick(t += rt::kMillisecond);
    }
    const double before = r.driver.digit(1).angle;
    intruder.send(encode_set(directed_id(kHostId, kFirstHandId + 1), monitor_table()[Prop::STAT], kStatReset, 4));
    int fault_tick = -1;
    for (int i = 0; i < 40; ++i) {
        r.tick(t += rt::kMillisecond);
        if (fault_tick < 0 && r.driver.state() == HandState::kFault) fault_tick = i;
    }
    print_message("puck 12 reset: fault at tick %d: %s\n", fault_tick, r.driver.fault_reason());
    assert_false(r.hand.puck(1)->awake());  // the reset took
    assert_true(fault_tick >= 0 && fault_tick <= dc.miss_limit + 2);
    assert_int_equal(r.driver.digit(1).fault, DigitFault::kMissedReplies);
    assert_non_null(std::strstr(r.driver.fault_reason(), "F2"));
    assert_true(std::abs(r.driver.digit(1).angle - before) < 0.01);  // no reading made up
    for (int d : {0, 2, 3}) assert_int_equal(r.driver.digit(d).fault, DigitFault::kNone);
    const double held = r.hand.truth(0).angle;
    for (int i = 0; i < 200; ++i) {
        r.driver.set_target(0, 1.2);
        r.tick(t += rt::kMillisecond);
    }
    assert_true(std::abs(r.hand.truth(0).angle - held) < 0.005);  // the others hold, new targets ignored
}

static void transient_misses_do_not_fault(void**) {
    Rig r;
    rt::Nanos t;
    started(r, t);
    can::FaultRule drop;
    drop.kind = can::FaultRule::Kind::kDrop;
    drop.id = 11 << 5;
    drop.mask = 0x3E0;
    drop.max_count = 3;
    r.bus.add_fault(drop);
    for (int i = 0; i < 50; ++i) r.tick(t += rt::kMillisecond);
    assert_int_equal(r.driver.counters().missed[0], 3);
    assert_int_equal(r.driver.digit(0).consecutive_misses, 0);
    assert_int_equal(r.driver.state(), HandState::kStreaming);
}

static void bus_off_safe_state(void**) {
    Rig r;
    rt::Nanos t;
    started(r, t);
    for (int i = 0; i < 200; ++i) {
        for (int d = 0; d < 4; ++d) r.driver.set_target(d, 0.4);
        r.tick(t += rt::kMillisecond);
    }
    r.host.set_bus_off();
    r.tick(t += rt::kMillisecond);
    assert_int_equal(r.driver.state(), HandState::kFault);
    print_message("%s\n", r.driver.fault_reason());
    assert_true(std::strstr(r.driver.fault_reason(), "bus-off") != nullptr);
    for (int d = 0; d < 4; ++d) assert_int_equal(r.driver.digit(d).fault, DigitFault::kBusOff);
    for (int i = 0; i < 20; ++i) r.tick(t += rt::kMillisecond);
    // the controller comes back: the driver streams the held positions, never new targets
    r.host.restart();
    const double held = r.hand.truth(2).angle;
    for (int i = 0; i < 200; ++i) {
        r.driver.set_target(2, 1.3);
        r.tick(t += rt::kMillisecond);
    }
    assert_true(std::abs(r.hand.truth(2).angle - held) < 0.005);
    assert_int_equal(r.driver.state(), HandState::kFault);
    assert_true(r.driver.counters().position_replies > 0);
}

static void interface_down_then_back(void**) {
    Rig r;
    rt::Nanos t;
    started(r, t);
    for (int i = 0; i < 500; ++i) {
        r.driver.set_target(1, 0.6);
        r.tick(t += rt::kMillisecond);
    }
    r.host.set_down(true);
    for (int i = 0; i < 10; ++i) r.tick(t += rt::kMillisecond);
    assert_int_equal(r.driver.state(), HandState::kFault);
    assert_int_equal(r.driver.digit(1).fault, DigitFault::kBusDown);
    assert_true(std::strstr(r.driver.fault_reason(), "down") != nullptr);
    assert_true(r.driver.counters().tx_failed >= 10);
    r.host.set_down(false);
    for (int i = 0; i < 200; ++i) {
        r.driver.set_target(1, 1.2);
        r.tick(t += rt::kMillisecond);
    }
    assert_int_equal(r.host.state(), can::BusState::kActive);
    assert_true(std::abs(r.hand.truth(1).angle - 0.6) < 0.01);  // held, not the new target
    assert_true(std::abs(r.driver.digit(1).angle - 0.6) < 0.01);  // readings flow again
}

static void duplicates_and_delays(void**) {
    Rig r;
    rt::Nanos t;
    started(r, t);
    can::FaultRule dup;
    dup.kind = can::FaultRule::Kind::kDuplicate;
    dup.id = 0x400;
    dup.mask = 0x400;  // every reply
    dup.probability = 0.05;
    r.bus.add_fault(dup);
    for (int i = 0; i < 200; ++i) r.tick(t += rt::kMillisecond);
    print_message("%llu duplicates dropped\n", static_cast<unsigned long long>(r.driver.counters().rx_unexpected));
    assert_true(r.driver.counters().rx_unexpected > 10);
    // a duplicate costs wire time, so now and then a reply slips past its tick; never a fault
    for (int d = 0; d < 4; ++d) assert_true(r.driver.counters().missed[d] < 5);
    assert_int_equal(r.driver.state(), HandState::kStreaming);
    readings_match_truth(r);
    r.bus.clear_faults();
    // F3's replies delayed past their tick: the first ones are missed and the late ones dropped;
    // in steady state a constant delay is indistinguishable from a fast reply to the next request
    // (the protocol has no sequence numbers; docs/barretthand.md)
    can::FaultRule late;
    late.kind = can::FaultRule::Kind::kDelay;
    late.id = 13 << 5;
    late.mask = 0x3E0;
    late.delay = 1500 * rt::kMicrosecond;
    r.bus.add_fault(late);
    for (int i = 0; i < 30; ++i) r.tick(t += rt::kMillisecond);
    assert_true(r.driver.counters().missed[2] >= 1);
    readings_match_truth(r);
}

static void deterministic_from_the_seed(void**) {
    // two identical rigs with probabilistic faults and noisy strain gauges: identical runs
    auto run = [](std::uint64_t seed, HandCounters& c, double& torque, double& angle) {
        hand_emu::HandEmuConfig hc;
        hc.object = &test::object("plush-doll");
        hc.seed = seed;
        Rig r(hc);
        can::FaultRule drop;
        drop.kind = can::FaultRule::Kind::kDrop;
        drop.id = 0x400;
        drop.mask = 0x400;
        drop.probability = 0.02;
        assert_string_equal(r.driver.start().c_str(), "");
        r.bus.add_fault(drop);
        rt::Nanos t = r.bus.now();
        for (int i = 0; i < 1500; ++i) {
            for (int d = 0; d < 3; ++d) r.driver.set_target(d, 0.8);
            r.tick(t += rt::kMillisecond);
        }
        c = r.driver.counters();
        torque = r.driver.digit(0).torque;
        angle = r.driver.digit(0).angle;
    };
    HandCounters a, b, c;
    double ta, tb, tc, aa, ab, ac;
    run(5, a, ta, aa);
    run(5, b, tb, ab);
    run(6, c, tc, ac);
    assert_true(ta == tb && aa == ab);
    assert_int_equal(a.missed[0], b.missed[0]);
    assert_int_equal(a.position_replies, b.position_replies);
    assert_true(a.missed[0] > 0);
    assert_true(ta > 0.1);  // in contact with the doll
    assert_true(ta != tc);  // another seed, other noise
}

static void hold_and_idle(void**) {
    Rig r;
    rt::Nanos t;
    started(r, t);
    for (int i = 0; i < 300; ++i) {
        r.driver.set_target(0, 0.7);
        r.tick(t += rt::kMillisecond);
    }
    r.driver.hold();
    assert_int_equal(r.driver.state(), HandState::kHold);
    for (int i = 0; i < 100; ++i) {
        r.driver.set_target(0, 0.1);
        r.tick(t += rt::kMillisecond);
    }
    assert_true(std::abs(r.hand.truth(0).angle - 0.7) < 0.01);
    r.driver.idle();
    for (int i = 0; i < 4; ++i) r.tick(t += rt::kMillisecond);
    for (int d = 0; d < 4; ++d) assert_int_equal(r.hand.puck(d)->mode(), Mode::kIdle);
    // the worm drive is not backdrivable: idle fingers stay put
    for (int i = 0; i < 100; ++i) r.tick(t += rt::kMillisecond);
    assert_true(std::abs(r.hand.truth(0).angle - 0.7) < 0.01);
    // resume: MODE 3 again, from where the fingers are, then new targets are followed
    r.driver.resume();
    assert_int_equal(r.driver.state(), HandState::kStreaming);
    for (int i = 0; i < 4; ++i) r.tick(t += rt::kMillisecond);
    for (int d = 0; d < 4; ++d) assert_int_equal(r.hand.puck(d)->mode(), Mode::kPid);
    assert_true(std::abs(r.hand.truth(0).angle - 0.7) < 0.01);
    for (int i = 0; i < 400; ++i) {
        r.driver.set_target(0, 0.3);
        r.tick(t += rt::kMillisecond);
    }
    assert_true(std::abs(r.hand.truth(0).angle - 0.3) < 0.01);
    // a fault latches: resume does nothing
    r.host.set_bus_off();
    r.tick(t += rt::kMillisecond);
    r.driver.resume();
    assert_int_equal(r.driver.state(), HandState::kFault);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(malformed_and_foreign_frames),
        cmocka_unit_test(garbage_payloads),
        cmocka_unit_test(missing_replies_fault_after_n_ticks),
        cmocka_unit_test(puck_reset_mid_run_faults_that_digit),
        cmocka_unit_test(transient_misses_do_not_fault),
        cmocka_unit_test(bus_off_safe_state),
        cmocka_unit_test(interface_down_then_back),
        cmocka_unit_test(duplicates_and_delays),
        cmocka_unit_test(deterministic_from_the_seed),
        cmocka_unit_test(hold_and_idle),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
