// Start-up on the emulated bus: the whole sequence and its timing, a missing or silent puck, each
// firmware table, a refused version, the strain-gauge option.
#include <string>

#include "tests/drivers/barrett/bh_fixture.hpp"
// after every standard header: cmocka's macros clash with libstdc++
#include "tests/support/cmocka.hpp"

using namespace teleop;
using namespace teleop::barrett;
using bh_test::Rig;

static void full_sequence_and_timing(void**) {
    Rig r;
    const std::string err = r.driver.start();
    assert_string_equal(err.c_str(), "");
    assert_int_equal(r.driver.state(), HandState::kStreaming);
    const StartupReport& s = r.driver.startup();
    for (int id = 11; id <= 14; ++id) assert_int_equal(s.found[id], 1);  // answered, STAT 0
    for (int id = 1; id <= 31; ++id)
        if (id < 11 || id > 14) assert_int_equal(s.found[id], 0);
    // wake one at a time, >= 10 ms apart, then >= 1 s before the STAT check
    for (int d = 1; d < 4; ++d) assert_true(s.t_wake[d] - s.t_wake[d - 1] >= 10 * rt::kMillisecond);
    assert_true(s.t_awake - s.t_wake[3] >= rt::kSecond);
    // enumeration: 27 silent ids x 5 ms
    assert_true(s.t_enumerated - s.t_begin >= 27 * 5 * rt::kMillisecond);
    // HI: fingers first, spread after the fingers are homed, >= 1 s of silence after each HI
    assert_true(s.t_fingers_homed - s.t_hi_fingers >= rt::kSecond);
    assert_true(s.t_hi_spread >= s.t_fingers_homed);
    assert_true(s.t_spread_homed - s.t_hi_spread >= rt::kSecond);
    for (int d = 0; d < 4; ++d) {
        const hand_emu::PuckEmu* p = r.hand.puck(d);
        assert_true(p->awake());
        assert_int_equal(p->mode(), Mode::kPid);
        assert_int_equal(p->counters().ignored_while_silent, 0);  // nothing said to a deaf puck
        assert_int_equal(p->counters().unknown_property, 0);
        assert_int_equal(p->counters().malformed, 0);
        assert_int_equal(s.version[d], 175);
        assert_true(s.strain[d] == (d != 3));
        // HI homed every digit to its open stop; the driver reads the angle there
        assert_true(r.driver.digit(d).angle < 0.01);
        assert_true(r.hand.truth(d).angle < 0.01);
    }
    assert_int_equal(r.hand.puck(0)->value(Prop::GRPB), 13);
    assert_int_equal(r.hand.puck(3)->value(Prop::GRPB), 7);
    // a second start is refused
    assert_true(r.driver.start().find("already") != std::string::npos);
}

static void missing_puck(void**) {
    hand_emu::HandEmuConfig hc;
    hc.present[2] = false;
    Rig r(hc);
    const std::string err = r.driver.start();
    print_message("%s\n", err.c_str());
    assert_true(err.find("puck 13 (F3)") != std::string::npos);
    assert_true(err.find("GET STAT") != std::string::npos);
    assert_int_equal(r.driver.state(), HandState::kOff);
    r.tick(r.bus.now() + rt::kMillisecond);  // a step before start does nothing
    assert_int_equal(r.driver.counters().ticks, 0);
}

static void silent_puck(void**) {
    hand_emu::HandEmuConfig hc;
    hc.silent[3] = true;
    Rig r(hc);
    const std::string err = r.driver.start();
    assert_true(err.find("puck 14 (spread)") != std::string::npos);
}

static void firmware_tables(void**) {
    for (int v : {175, 160, 145, 142, 132}) {
        hand_emu::HandEmuConfig hc;
        hc.version = v;
        Rig r(hc);
        assert_string_equal(r.driver.start().c_str(), "");
        assert_int_equal(r.driver.startup().version[0], v);
    }
    // mixed versions with the same layout of the hand's properties are fine
    hand_emu::HandEmuConfig mixed;
    mixed.versions = {175, 150, 132, 175};
    Rig ok(mixed);
    assert_string_equal(ok.driver.start().c_str(), "");
}

static void unknown_version_refused(void**) {
    hand_emu::HandEmuConfig hc;
    hc.versions = {175, 175, 120, 175};
    Rig r(hc);
    const std::string err = r.driver.start();
    print_message("%s\n", err.c_str());
    assert_true(err.find("firmware version 120") != std::string::npos);
    assert_true(err.find("puck 13") != std::string::npos);
    assert_int_equal(r.driver.state(), HandState::kOff);
}

static void already_awake_pucks_are_not_woken(void**) {
    hand_emu::HandEmuConfig hc;
    hc.auto_wake = 2 * rt::kMillisecond;  // newer firmware enters main on its own
    Rig r(hc);
    r.bus.advance_to(10 * rt::kMillisecond);
    assert_string_equal(r.driver.start().c_str(), "");
    for (int d = 0; d < 4; ++d) assert_int_equal(r.driver.startup().t_wake[d], 0);
    assert_int_equal(r.driver.startup().found[11], 3);  // STAT 2 + 1
}

static void strain_gauge_option(void**) {
    hand_emu::HandEmuConfig hc;
    hc.strain_gauges = false;
    {
        Rig r(hc);
        const std::string err = r.driver.start();
        assert_true(err.find("strain-gauge") != std::string::npos);
    }
    HandConfig dc;
    dc.require_strain_gauges = false;
    Rig r(hc, dc);
    assert_string_equal(r.driver.start().c_str(), "");
    rt::Nanos t = r.bus.now();
    for (int i = 0; i < 20; ++i) r.tick(t += rt::kMillisecond);
    assert_false(r.driver.digit(0).torque_valid);
    assert_true(r.driver.digit(0).position_age <= 2 * rt::kMillisecond);
    assert_int_equal(r.driver.state(), HandState::kStreaming);
}

static void bus_down_at_start(void**) {
    Rig r;
    r.host.set_down(true);
    const std::string err = r.driver.start();
    assert_true(err.find("down") != std::string::npos);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(full_sequence_and_timing), cmocka_unit_test(missing_puck),
        cmocka_unit_test(silent_puck),              cmocka_unit_test(firmware_tables),
        cmocka_unit_test(unknown_version_refused),  cmocka_unit_test(already_awake_pucks_are_not_woken),
        cmocka_unit_test(strain_gauge_option),      cmocka_unit_test(bus_down_at_start),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
