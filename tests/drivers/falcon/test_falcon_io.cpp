// The 1 kHz I/O step on the emulated Falcon: homing and LEDs, position against ground truth,
// forces coming back from the mechanism (and pushing the hand), buttons, link faults, disconnect.
#include <cmath>
#include <cstdio>
#include <cstring>

#include "rt/lockstep_runner.hpp"
#include "tests/drivers/falcon/falcon_rig.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/alloc_interpose.hpp"
// cmocka.h defines macros that clash with Eigen: include it last.
#include "tests/support/cmocka.hpp"

using namespace teleop;
using namespace teleop::falcon;
using falcon::testing::Rig;

static bool zero(const Command& c) { return c.motor[0] == 0 && c.motor[1] == 0 && c.motor[2] == 0; }

static void homing_leds_and_no_force_before(void**) {
    Rig rig;
    assert_string_equal(rig.start().c_str(), "");
    assert_int_equal(static_cast<int>(rig.driver.sample().fault), static_cast<int>(Fault::none));
    rig.driver.set_force(Vec3(0, 0, 3));  // asked for, but not before homing
    rig.run(50);
    assert_false(rig.driver.sample().homed);
    assert_int_equal(rig.emu.leds(), kLedRed);
    assert_true(rig.emu.last_command().homing_mode);
    assert_true(zero(rig.emu.last_command()));
    assert_true(rig.emu.applied_force().norm() < 1e-12);
    assert_true(rig.home());
    assert_int_equal(rig.emu.homed_axes(), 7);
    assert_int_equal(rig.emu.leds(), kLedGreen);
    assert_false(rig.emu.last_command().homing_mode);
    assert_false(zero(rig.emu.last_command()));  // the force now goes out
    assert_int_equal(rig.driver.counters().missed_replies, 0);
}

static void position_tracks_ground_truth(void**) {
    Rig rig;
    assert_string_equal(rig.start().c_str(), "");
    assert_true(rig.home());
    using W = falcon_emu::HandWaypoint;
    const rt::Nanos ms = rt::kMillisecond;
    rig.emu.script_hand({W{rig.t, {0, 0, 0.11}, 0}, W{rig.t + 400 * ms, {0.03, -0.02, 0.14}, 0},
                         W{rig.t + 800 * ms, {-0.03, 0.03, 0.09}, 0}, W{rig.t + 1200 * ms, {0, 0, 0.12}, 0}});
    double worst = 0, worst_v = 0, sum_v2 = 0;
    for (int i = 0; i < 1300; ++i) {
        rig.tick();
        const FalconSample& s = rig.driver.sample();
        assert_true(s.fresh && s.position_valid);
        worst = std::fmax(worst, (s.position - rig.emu.true_position()).norm());
        if (i > 50) {
            const double ev = (s.velocity - rig.emu.true_velocity()).norm();
            worst_v = std::fmax(worst_v, ev);
            sum_v2 += ev * ev;
        }
    }
    const double rms_v = std::sqrt(sum_v2 / 1249);
    std::printf("# worst position error %.3g m; velocity error worst %.3g, rms %.3g m/s\n", worst, worst_v, rms_v);
    assert_true(worst < 0.15e-3);  // encoder quantisation (~0.05 mm per count)
    // A 50 Hz filter lags ~3 ms; the hand's corners make the true velocity jump.
    assert_true(worst_v < 0.1);
    assert_true(rms_v < 0.02);
    assert_int_equal(rig.driver.counters().fk_failures, 0);
}

static void requested_force_comes_back(void**) {
    Rig rig;
    assert_string_equal(rig.start().c_str(), "");
    assert_true(rig.home());
    const Vec3 forces[] = {{0, 0, 2}, {-1.5, 0.5, 0}, {1, 1, -1}, {0, -3, 1}};
    for (const Vec3& F : forces) {
        rig.driver.set_force(F);
        rig.run(2);
        const Vec3 got = rig.emu.applied_force();
        assert_true((got - F).norm() < 0.01 * F.norm() + 0.01);
    }
    // Beyond saturation: same direction, less magnitude, the busiest motor at the limit.
    const Vec3 big(30, 0, 0);  // limited to 8.9 N first, which along x still saturates a motor
    rig.driver.set_force(big);
    rig.run(2);
    const Vec3 got = rig.emu.applied_force();
    assert_true(got.norm() < big.norm());
    assert_true(got.dot(big) / (got.norm() * big.norm()) > 0.9999);
    int peak = 0;
    for (auto m : rig.emu.last_command().motor) peak = std::max(peak, std::abs(static_cast<int>(m)));
    assert_int_equal(peak, 4095);
    assert_true(rig.driver.counters().saturated_commands > 0);
    // The rendered force pushes back on the hand: +2 N along z against a 300 N/m hand.
    rig.emu.set_hand_reference(Vec3(0, 0, 0.11));
    rig.driver.set_force(Vec3(0, 0, 2));
    rig.run(1500);
    const double dz = rig.emu.true_position().z() - 0.11;
    std::printf("# grip displaced %.4g m under 2 N (hand 300 N/m)\n", dz);
    assert_true(std::fabs(dz - 2.0 / 300.0) < 0.6e-3);  // friction 0.1 N → ±0.33 mm
    assert_true((rig.emu.hand_force() + rig.emu.applied_force()).norm() < 0.15);
}

static void buttons_follow_the_script(void**) {
    Rig rig;
    assert_string_equal(rig.start().c_str(), "");
    using W = falcon_emu::HandWaypoint;
    const rt::Nanos ms = rt::kMillisecond;
    rig.emu.script_hand({W{rig.t, {0, 0, 0.11}, 0}, W{rig.t + 10 * ms, {0, 0, 0.11}, kButtonPlus},
                         W{rig.t + 20 * ms, {0, 0, 0.11}, kButtonForward | kButtonMinus},
                         W{rig.t + 30 * ms, {0, 0, 0.11}, kButtonCenter}, W{rig.t + 40 * ms, {0, 0, 0.11}, 0}});
    const std::uint8_t expect[] = {0, kButtonPlus, kButtonForward | kButtonMinus, kButtonCenter, 0};
    for (int seg = 0; seg < 5; ++seg) {
        rig.run(10);
        assert_int_equal(rig.driver.sample().buttons, expect[seg]);
    }
}

static void split_merged_stray_and_status_only(void**) {
    Rig rig;
    assert_string_equal(rig.start().c_str(), "");
    rig.run(10);
    rig.emu.link_faults().split_replies = 30;  // 14 + 2
    rig.run(30);
    assert_int_equal(rig.driver.counters().missed_replies, 0);
    rig.emu.link_faults().split_at = 3;
    rig.emu.link_faults().split_replies = 5;
    rig.emu.link_faults().status_only_reads = 2;
    rig.run(5);
    assert_int_equal(rig.driver.counters().missed_replies, 0);
    assert_true(rig.driver.ftdi_counters().status_only_packets >= 2);
    const std::uint8_t junk[] = {0x00, '<', 'A', '>', 0xFF, '<', 'B', 'B'};
    rig.emu.inject_stray(junk, sizeof junk);
    rig.tick();
    assert_true(rig.driver.sample().fresh);
    assert_true(rig.driver.frame_counters().discarded_bytes >= sizeof junk);
    for (std::size_t i = 0; i < 3; ++i) assert_int_equal(rig.driver.sample().encoders[i], rig.emu.encoders()[i]);
    // Merged: one tick without, the next with two replies (the newer wins).
    rig.emu.link_faults().merge_replies = 1;
    rig.run(2);
    assert_int_equal(rig.driver.counters().missed_replies, 1);
    assert_int_equal(rig.driver.counters().extra_replies, 1);
    assert_int_equal(static_cast<int>(rig.driver.sample().fault), static_cast<int>(Fault::none));
}

static void missed_replies_then_no_reply_fault(void**) {
    Rig rig;
    assert_string_equal(rig.start().c_str(), "");
    assert_true(rig.home());
    rig.driver.set_force(Vec3(0, 0, 1.5));
    rig.run(5);
    assert_false(zero(rig.emu.last_command()));
    rig.emu.link_faults().drop_replies = 3;
    rig.run(4);
    assert_int_equal(rig.driver.counters().missed_replies, 3);
    assert_int_equal(static_cast<int>(rig.driver.sample().fault), static_cast<int>(Fault::none));
    assert_true(rig.driver.sample().fresh);
    rig.emu.link_faults().timeout_outs = 2;  // writes that time out cost a reply each, no fault
    rig.run(3);
    assert_int_equal(rig.driver.counters().write_errors, 2);
    assert_int_equal(rig.driver.counters().missed_replies, 5);
    assert_int_equal(static_cast<int>(rig.driver.sample().fault), static_cast<int>(Fault::none));
    assert_true(rig.driver.sample().fresh);
    rig.emu.link_faults().drop_replies = 1000;
    rig.run(25);
    assert_int_equal(static_cast<int>(rig.driver.sample().fault), static_cast<int>(Fault::no_reply));
    assert_non_null(std::strstr(rig.driver.fault_message(), "stopped answering"));
    assert_true(zero(rig.emu.last_command()));  // what reached the device last is zero force
    rig.emu.link_faults().drop_replies = 0;
    rig.run(10);  // replies are back, but the fault latches: zero force until restarted
    assert_true(zero(rig.emu.last_command()));
    assert_true(rig.emu.applied_force().norm() < 1e-12);
}

static void disconnect_mid_run(void**) {
    Rig rig;
    assert_string_equal(rig.start().c_str(), "");
    assert_true(rig.home());
    rig.driver.set_force(Vec3(1, 0, 2));
    rig.run(5);
    assert_true(rig.emu.applied_force().norm() > 1.0);
    rig.emu.link_faults().unplug_after_outs = 1;  // cable pulled between command and reply
    rig.tick();
    const FalconSample& s = rig.driver.sample();
    assert_int_equal(static_cast<int>(s.fault), static_cast<int>(Fault::disconnected));
    std::printf("# %s\n", rig.driver.fault_message());
    assert_non_null(std::strstr(rig.driver.fault_message(), "disconnected during reply read"));
    assert_non_null(std::strstr(rig.driver.fault_message(), "reconnect"));
    assert_true(zero(rig.driver.last_command()));
    const std::uint64_t writes = rig.driver.ftdi_counters().bytes_out;
    rig.emu.plug();
    rig.run(100);  // latched: nothing more is written, and the device's watchdog zeroes its motors
    assert_int_equal(rig.driver.ftdi_counters().bytes_out, writes);
    assert_true(rig.emu.applied_force().norm() < 1e-12);
    assert_true(rig.emu.counters().watchdog_trips >= 1);
}

static void unplugged_before_write(void**) {
    Rig rig;
    assert_string_equal(rig.start().c_str(), "");
    rig.run(3);
    rig.emu.unplug();
    rig.tick();
    assert_int_equal(static_cast<int>(rig.driver.sample().fault), static_cast<int>(Fault::disconnected));
    assert_non_null(std::strstr(rig.driver.fault_message(), "command write"));
    assert_true(zero(rig.driver.last_command()));
}

static void bogus_encoders_flag_fk_failure(void**) {
    Rig rig;
    assert_string_equal(rig.start().c_str(), "");
    rig.run(5);
    const Vec3 before = rig.driver.sample().position;
    Reply bad;
    bad.encoder = {30000, -30000, 30000};  // no pose gives these angles
    Frame f;
    encode_reply(bad, f);
    rig.emu.link_faults().drop_replies = 1;
    rig.emu.inject_stray(f.data(), f.size());
    rig.tick();
    assert_int_equal(rig.driver.counters().fk_failures, 1);
    assert_false(rig.driver.sample().position_valid);
    assert_true(rig.driver.sample().position == before);
    rig.tick();
    assert_true(rig.driver.sample().position_valid);
}

static void force_magnitude_limited(void**) {
    Rig rig;
    assert_string_equal(rig.start().c_str(), "");
    assert_true(rig.home());
    rig.driver.set_force(Vec3(0, 0, -12));  // within the motors' reach along z, above 8.9 N
    rig.run(2);
    const Vec3 got = rig.emu.applied_force();
    assert_true(std::fabs(got.norm() - 8.9) < 0.1);
    assert_true(got.normalized().dot(Vec3(0, 0, -1)) > 0.9999);
    assert_int_equal(rig.driver.counters().clamped_forces, 1);
    FalconConfig c;
    c.force_limit_n = 0;
    FalconDriver d(rig.opener, c);
    assert_non_null(std::strstr(d.start().c_str(), "force_limit_n"));
    c.force_limit_n = kMaxForceN + 0.1;  // a config may lower the ceiling, never raise it
    assert_non_null(std::strstr(validate(c).c_str(), "force_limit_n must be in (0, 8.9] N"));
}

static void bad_force_and_config(void**) {
    Rig rig;
    assert_string_equal(rig.start().c_str(), "");
    assert_true(rig.home());
    rig.driver.set_force(Vec3(NAN, 1, 1));
    rig.run(2);
    assert_int_equal(rig.driver.counters().rejected_forces, 1);
    assert_true(zero(rig.emu.last_command()));
    FalconConfig c;
    c.force.command_limit = 0;
    FalconDriver d(rig.opener, c);
    const std::string e = d.start();
    assert_non_null(std::strstr(e.c_str(), "command_limit"));
}

static void hot_path_does_not_allocate(void**) {
    Rig rig;
    assert_string_equal(rig.start().c_str(), "");
    assert_true(rig.home());
    using W = falcon_emu::HandWaypoint;
    rig.emu.script_hand({W{rig.t, {0, 0, 0.11}, 0}, W{rig.t + 300 * rt::kMillisecond, {0.02, 0.01, 0.13}, kButtonPlus}});
    const char* why = "";
    if (!teleop::test::alloc_counter_start(&why)) fail_msg("allocation counter unavailable: %s", why);
    const auto before = teleop::test::alloc_counts();
    for (int i = 0; i < 400; ++i) {
        rig.driver.set_force(Vec3(0.5, -0.5, 1.0 + 0.001 * i));
        if (i == 100) rig.emu.link_faults().split_replies = 20;
        if (i == 200) rig.emu.link_faults().merge_replies = 2;
        if (i == 300) rig.emu.link_faults().drop_replies = 2;
        rig.tick();  // emulator physics, emulated USB, driver I/O step
    }
    const auto after = teleop::test::alloc_counts();
    std::printf("# allocation counter: %s\n", teleop::test::alloc_counter_mechanism());
    assert_int_equal(after.allocations - before.allocations, 0);
    assert_true(rig.driver.counters().missed_replies >= 2);  // the faults did happen
}

static void runs_under_the_lockstep_runner(void**) {
    // The emulator and the driver as two 1 kHz loops of rt::LockstepRunner: the emulator (device
    // side) at the higher priority, so at each instant the physics moves before the driver reads.
    Rig rig;
    assert_string_equal(rig.start().c_str(), "");
    rt::LockstepRunner runner(42, rig.t);
    runner.add(rig.emu, rt::kMillisecond, 0, 2, "falcon_emu");  // phase is relative to the start
    runner.add(rig.driver, rt::kMillisecond, 0, 1, "falcon");
    rig.script_homing();
    runner.run_for(2500 * rt::kMillisecond);
    assert_true(rig.driver.sample().homed);
    assert_int_equal(rig.emu.leds(), kLedGreen);
    assert_int_equal(rig.driver.counters().missed_replies, 0);
    assert_int_equal(rig.driver.counters().ticks, 2500);
    assert_true((rig.driver.sample().position - rig.emu.true_position()).norm() < 0.15e-3);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(homing_leds_and_no_force_before),
        cmocka_unit_test(position_tracks_ground_truth),
        cmocka_unit_test(requested_force_comes_back),
        cmocka_unit_test(buttons_follow_the_script),
        cmocka_unit_test(split_merged_stray_and_status_only),
        cmocka_unit_test(missed_replies_then_no_reply_fault),
        cmocka_unit_test(disconnect_mid_run),
        cmocka_unit_test(unplugged_before_write),
        cmocka_unit_test(bogus_encoders_flag_fk_failure),
        cmocka_unit_test(force_magnitude_limited),
        cmocka_unit_test(bad_force_and_config),
        cmocka_unit_test(hot_path_does_not_allocate),
        cmocka_unit_test(runs_under_the_lockstep_runner),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
