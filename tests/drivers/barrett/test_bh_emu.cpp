// The hand emulator on its own, driven by raw puck frames: monitor mode, tables, reply groups and
// lengths, silence after HI, modes and commands, TSTOP, MT/MV, packed torque, joint limits, the
// worm drive, drive compliance, breakaway, the strain gauge and the object library.
#include <cmath>
#include <string>
#include <vector>

#include "drivers/barrett/convert.hpp"
#include "drivers/barrett/properties.hpp"
#include "drivers/barrett/puck.hpp"
#include "drivers/can/emu_bus.hpp"
#include "drivers/can/emu_port.hpp"
#include "drivers/hand_emu/hand_emu.hpp"
#include "drivers/hand_emu/strain_gauge.hpp"
#include "tests/support/objects_file.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;
using namespace teleop::barrett;
using namespace teleop::hand_emu;

namespace {
const PropertyTable& T() { return *motor_table(175, 11, nullptr); }

struct Bench {
    can::EmuBus bus;
    can::EmuPort host{bus};
    HandEmu hand;
    explicit Bench(const HandEmuConfig& c = {}) : hand(bus, c) {}
    void set(int id, Prop p, std::int32_t v) { host.send(encode_set(directed_id(0, id), T()[p], v, T().set_dlc(p))); }
    void wait(rt::Nanos d) { bus.advance_to(bus.now() + d); }
    // GET and the first reply from `id` within 20 ms; false when it stays silent
    bool get(int id, std::uint8_t wire, can::Frame& out) {
        host.send(encode_get(directed_id(0, id), wire));
        const rt::Nanos until = bus.now() + 20 * rt::kMillisecond;
        while (bus.now() < until)
            if (host.receive(out, until - bus.now()) == can::RxStatus::kFrame && split_id(out.id).from == id) return true;
        return false;
    }
    std::int32_t value(int id, Prop p) {
        can::Frame f;
        assert_true(get(id, T()[p], f));
        PropertyReply r{};
        assert_int_equal(decode_property_reply(f, r), DecodeStatus::kOk);
        return r.value;
    }
    void wake_all() {
        for (int id = 11; id <= 14; ++id) host.send(encode_set(directed_id(0, id), 5, 2, 4));
        wait(200 * rt::kMillisecond);
    }
    void home_all() {
        for (int id = 11; id <= 14; ++id) set(id, Prop::CMD, 13);
        wait(3 * rt::kSecond);
    }
};
}  // namespace

static void monitor_mode_then_main(void**) {
    Bench b;
    can::Frame f;
    // monitor: STAT answers 0 on group 6 with DLC 4; P is not in the monitor table -> silence
    assert_true(b.get(11, 5, f));
    assert_int_equal(f.id, 0x566);
    assert_int_equal(f.dlc, 4);
    assert_int_equal(f.data[2], 0);
    assert_false(b.get(11, 48, f));
    assert_int_equal(b.hand.puck(0)->counters().unknown_property, 1);
    // the hand group is not heard in monitor mode, group 0 is
    b.host.send(encode_get(group_id(0, 5), 5));
    b.wait(5 * rt::kMillisecond);
    assert_int_equal(b.host.receive(f, 0), can::RxStatus::kTimeout);
    b.host.send(encode_get(group_id(0, 0), 5));
    b.wait(5 * rt::kMillisecond);
    int n = 0;
    while (b.host.receive(f, 0) == can::RxStatus::kFrame) ++n;
    assert_int_equal(n, 4);
    // wake: silent for a while, then the main table
    b.host.send(encode_set(directed_id(0, 12), 5, 2, 4));
    b.wait(rt::kMillisecond);
    assert_false(b.get(12, 5, f));
    assert_true(b.hand.puck(1)->counters().ignored_while_silent > 0);
    b.wait(200 * rt::kMillisecond);
    assert_int_equal(b.value(12, Prop::STAT), 2);
    assert_int_equal(b.value(12, Prop::VERS), 175);
    assert_int_equal(b.value(12, Prop::ROLE), 5 | 0x0800);
    assert_int_equal(b.value(14, Prop::ROLE), 5);  // the spread has no strain gauge
    // 32-bit properties reply with DLC 6, 16-bit with DLC 4
    assert_true(b.get(12, T()[Prop::CT], f));
    assert_int_equal(f.dlc, 6);
    PropertyReply r{};
    decode_property_reply(f, r);
    assert_int_equal(r.value, 195000);
    assert_true(b.get(12, T()[Prop::MT], f));
    assert_int_equal(f.dlc, 4);
    // GET P: group 3, 6 bytes with bit 7 set on a finger
    assert_true(b.get(12, 48, f));
    assert_int_equal(f.id, 0x583);
    assert_int_equal(f.dlc, 6);
    assert_true((f.data[0] & 0x80) && (f.data[3] & 0x80));
    // unknown property id and malformed frames: silence, counted
    assert_false(b.get(12, 127, f));
    can::Frame bad = encode_set(directed_id(0, 12), 8, 3, 6);
    bad.dlc = 3;
    b.host.send(bad);
    b.wait(rt::kMillisecond);
    assert_int_equal(b.hand.puck(1)->counters().malformed, 1);
    assert_int_equal(b.hand.puck(1)->mode(), Mode::kIdle);
}

static void hi_silence_and_homing(void**) {
    HandEmuConfig c;
    c.q0 = {1.0, 1.0, 1.0, 2.0};
    Bench b(c);
    b.wake_all();
    b.set(11, Prop::CMD, 13);
    b.set(14, Prop::CMD, 13);
    b.wait(rt::kMillisecond);
    can::Frame f;
    assert_false(b.get(11, T()[Prop::MODE], f));  // deaf after HI
    b.wait(3 * rt::kSecond);
    assert_int_equal(b.value(11, Prop::MODE), 0);  // fingers end idle
    assert_int_equal(b.value(14, Prop::MODE), 3);  // the spread holds
    assert_true(b.hand.truth(0).angle < 1e-3);
    assert_true(b.hand.truth(3).angle < 1e-3);
    assert_true(std::abs(b.hand.puck(0)->encoder()) < 50);  // re-zeroed at the stop
    assert_true(std::abs(b.hand.truth(1).angle - 1.0) < 1e-9);  // F2 was not homed
}

static void trapezoidal_close_open_and_hold(void**) {
    Bench b;
    b.wake_all();
    b.home_all();
    // CMD C closes F1 to CT (195000 counts ~ 2.39 rad), MV 200 cts/ms -> about 1 s, then HOLD 0 -> idle
    b.set(11, Prop::CMD, 18);
    b.wait(300 * rt::kMillisecond);
    assert_int_equal(b.value(11, Prop::MODE), 5);
    const double mid = b.hand.truth(0).angle;
    assert_true(mid > 0.3 && mid < 1.5);  // MV-limited, not a jump
    b.wait(2 * rt::kSecond);
    assert_int_equal(b.value(11, Prop::MODE), 0);
    assert_true(std::abs(b.hand.truth(0).angle - 195000 / kInnerCountsPerRad) < 0.01);
    // MODE 5 to E with HOLD 1 ends in MODE 3
    b.set(11, Prop::HOLD, 1);
    b.set(11, Prop::E, 40000);
    b.set(11, Prop::MODE, 5);
    b.wait(2 * rt::kSecond);
    assert_int_equal(b.value(11, Prop::MODE), 3);
    assert_true(std::abs(b.hand.puck(0)->encoder() - 40000) < 300);
    // CMD M to DP, CMD O to OT, CMD T stops
    b.set(12, Prop::CMD, 19);
    b.wait(2 * rt::kSecond);
    assert_true(std::abs(b.hand.puck(1)->encoder() - 45000) < 300);
    b.set(12, Prop::CMD, 20);
    b.wait(100 * rt::kMillisecond);
    b.set(12, Prop::CMD, 21);
    const std::int32_t stopped = b.hand.puck(1)->encoder();
    b.wait(500 * rt::kMillisecond);
    assert_true(std::abs(b.hand.puck(1)->encoder() - stopped) < 2000);
    assert_true(b.hand.puck(1)->encoder() > 1000);  // did not reach OT = 0
}

static void tstop_ends_a_stalled_move(void**) {
    HandEmuConfig c;
    c.object = &test::object("water-bottle");
    c.breakaway_torque = 50.0;  // no clutch: let the finger stall on the object
    Bench b(c);
    b.wake_all();
    b.home_all();
    b.set(11, Prop::MT, 300);  // ~1.9 N·m at the joint
    b.set(11, Prop::CMD, 18);
    // the motor creeps towards its stall torque (time constant ~1 s through the compliance)
    b.wait(8 * rt::kSecond);
    assert_int_equal(b.value(11, Prop::MODE), 0);  // TSTOP 50 ms without progress ended it
    assert_true(b.hand.truth(0).in_contact);
    assert_true(b.hand.truth(0).angle < 195000 / kInnerCountsPerRad - 0.2);
}

static void velocity_torque_and_limits(void**) {
    Bench b;
    b.wake_all();
    b.home_all();
    // VELOCITY: V = 100 cts/ms for 500 ms -> 50000 counts; V above MV is clamped
    b.set(11, Prop::V, 100);
    b.set(11, Prop::MODE, 4);
    b.wait(500 * rt::kMillisecond);
    b.set(11, Prop::MODE, 3);
    assert_true(std::abs(b.hand.puck(0)->encoder() - 50000) < 1500);
    b.set(12, Prop::MV, 50);
    b.set(12, Prop::V, 400);
    b.set(12, Prop::MODE, 4);
    b.wait(500 * rt::kMillisecond);
    b.set(12, Prop::MODE, 3);
    assert_true(std::abs(b.hand.puck(1)->encoder() - 25000) < 1500);
    // TORQUE with T far above MT runs at the MT-limited speed, then the joint stop holds it at 140°
    b.set(13, Prop::MT, 1000);
    b.set(13, Prop::T, 8000);
    b.set(13, Prop::MODE, 2);
    b.wait(200 * rt::kMillisecond);
    const double v = b.hand.truth(2).angle / 0.2;
    assert_true(std::abs(v - 100.0 * 1000 / kInnerCountsPerRad) < 0.1);  // 100 cts/s per unit
    b.wait(3 * rt::kSecond);
    assert_true(std::abs(b.hand.truth(2).angle - kInnerMax) < 1e-6);
    assert_true(b.hand.puck(2)->physics().state().at_stop);
    // the spread stops at 180°
    b.set(14, Prop::T, 3000);
    b.set(14, Prop::MODE, 2);
    b.wait(3 * rt::kSecond);
    assert_true(std::abs(b.hand.truth(3).angle - kSpreadMax) < 1e-6);
    // packed torque by PIDX: F1..spread take values 1..4
    const std::int32_t t[4] = {-500, 600, -700, 800};
    b.host.send(encode_packed_torque(group_id(0, 5), T()[Prop::T], t));
    b.wait(rt::kMillisecond);
    for (int d = 0; d < 4; ++d) assert_int_equal(b.hand.puck(d)->value(Prop::T), t[d]);
}

static void worm_drive_compliance_and_breakaway(void**) {
    HandEmuConfig c;
    c.object = &test::object("toy-egg");
    Bench b(c);
    b.wake_all();
    b.home_all();
    // idle is not backdrivable: the object cannot push the finger open
    b.set(11, Prop::MODE, 3);
    b.host.send(encode_set(directed_id(0, 11), 48, static_cast<std::int32_t>(1.2 * kInnerCountsPerRad), 6));
    b.wait(rt::kSecond);
    const DigitTruth pressed = b.hand.truth(0);
    assert_true(pressed.in_contact && pressed.torque > 0.5);
    b.set(11, Prop::MODE, 0);
    b.wait(rt::kSecond);
    assert_true(std::abs(b.hand.truth(0).angle - pressed.angle) < 1e-6);
    assert_true(std::abs(b.hand.truth(0).torque - pressed.torque) < 1e-6);
    // a contact measures no stiffer than the finger's own drive: τ <= k_d·(q_drive − q_contact)
    const FingerState& s = b.hand.puck(0)->physics().state();
    const double q_contact = test::object("toy-egg").contact_angle[0];
    assert_true(s.torque <= c.drive_stiffness * (s.q_drive - q_contact) + 1e-9);
    // closing further past the breakaway torque: the inner link stops, the motor keeps turning
    b.set(11, Prop::MODE, 3);
    b.host.send(encode_set(directed_id(0, 11), 48, static_cast<std::int32_t>(2.2 * kInnerCountsPerRad), 6));
    b.wait(rt::kSecond);
    assert_true(b.hand.truth(0).broken_away);
    const std::int32_t motor = b.hand.puck(0)->encoder(), sec = b.hand.puck(0)->secondary();
    assert_true(breakaway(motor, sec, 9500));
    assert_true(b.hand.truth(0).torque < c.breakaway_torque + 0.1);
}

static void strain_gauge_model(void**) {
    assert_int_equal(StrainGauge::quantise(0.0), 2048);
    assert_int_equal(StrainGauge::quantise(1.0), 4095);   // saturates
    assert_int_equal(StrainGauge::quantise(-1.0), 0);
    assert_int_equal(StrainGauge::quantise(-5.0), 0);
    assert_int_equal(StrainGauge::quantise(0.5), 3072);
    assert_int_equal(StrainGauge::quantise(2.0 / 4096), 2049);  // one count = 0.488 mN·m
    StrainGauge sg(7);
    double sum = 0, sq = 0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) {
        const double tau = (sg.sample(0.3) - 2048) * (2.0 / 4096);
        sum += tau;
        sq += tau * tau;
    }
    const double mean = sum / n, sd = std::sqrt(sq / n - mean * mean);
    assert_true(std::abs(mean - 0.3) < 0.001);
    assert_true(std::abs(sd - 0.02) < 0.001);  // σ = 0.02 N·m (0.04 N·m read as 2σ)
    StrainGauge a(3), b(3);
    for (int i = 0; i < 100; ++i) assert_int_equal(a.sample(0.1), b.sample(0.1));  // seeded
}

static void object_library(void**) {
    double prev_k = 0;
    for (const char* name : {"plush-doll", "ocean-ball", "tennis-ball", "toy-egg"}) {
        const HuntCrossley* o = &test::object(name);
        assert_true(o->k > prev_k);  // the paper's order, softest to hardest
        prev_k = o->k;
        // Eq. (4): τ = k·xⁿ + λ·xⁿ·ẋ
        const double x = 0.2, xd = 0.5;
        assert_true(std::abs(contact_torque(*o, x, xd) - (o->k + o->lambda * xd) * std::pow(x, o->n)) < 1e-12);
        assert_true(contact_torque(*o, -0.1, 1.0) == 0.0);
        assert_true(contact_torque(*o, 0.1, -1e6) == 0.0);  // never pulls
    }
    assert_non_null(test::objects().find("water-bottle"));
    assert_null(test::objects().find("rubber-duck"));
    assert_string_equal(test::object("toy-egg").label.c_str(), "plastic toy egg");
    // the emulated finger on the ocean ball reproduces k: τ/x^n at rest equals k
    HandEmuConfig c;
    c.object = &test::object("ocean-ball");
    Bench b(c);
    b.wake_all();
    b.home_all();
    b.set(11, Prop::MODE, 3);
    b.host.send(encode_set(directed_id(0, 11), 48, static_cast<std::int32_t>(1.15 * kInnerCountsPerRad), 6));
    b.wait(2 * rt::kSecond);
    const HuntCrossley* o = &test::object("ocean-ball");
    const DigitTruth t = b.hand.truth(0);
    const double x = t.angle - o->contact_angle[0];
    assert_true(x > 0.1);
    assert_true(std::abs(t.torque / std::pow(x, o->n) - o->k) < 0.01 * o->k);
    // removing the object releases the finger
    b.hand.place_object(nullptr);
    b.wait(50 * rt::kMillisecond);
    assert_false(b.hand.truth(0).in_contact);
    assert_true(b.hand.truth(0).torque < 1e-9);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(monitor_mode_then_main),
        cmocka_unit_test(hi_silence_and_homing),
        cmocka_unit_test(trapezoidal_close_open_and_hold),
        cmocka_unit_test(tstop_ends_a_stalled_move),
        cmocka_unit_test(velocity_torque_and_limits),
        cmocka_unit_test(worm_drive_compliance_and_breakaway),
        cmocka_unit_test(strain_gauge_model),
        cmocka_unit_test(object_library),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
