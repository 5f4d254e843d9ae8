// rt.period_us: both boxes with every loop at 5 ms (200 Hz; the rt tier runs 100 Hz under software
// emulation, docs/rt-tier.md) in lockstep. The loops take the period, and what is counted in ticks
// follows it: the scripted operator's clock, the finger guard's rate limit, the control core's
// tick rate; the caps hold. Not asserted, printed: the Exp. 2 trial's outcome. At 200 Hz the
// pre-contact does not complete (the contact filter and the estimator count ticks tuned at 1 kHz).
// This header once recorded a true pre-contact force of 2.65 N; on 24 December 2026 it held 1.969 N
// and the pre-contact aborted for its hold, its convergence or its release (bench-cap,
// docs/mapping.md), which is why the period is for the rt tier's link checks only (docs/config.md).
#include <cstdio>

#include "control/hand_shape.hpp"
#include "rt/app/telemetry.hpp"
#include "tests/system/sys_rig.hpp"
#include "tests/system/box_telemetry.hpp"  // after the product headers: cmocka defines fail()
#include "tests/support/cmocka.hpp"

using namespace teleop;

static void loops_at_200_hz(void**) {
    sys_test::Rig rig;
    const bool built = rig.build(R"(["tennis-ball"])", 1, "period_us = 5000\n", "period_us = 5000\n");
    if (!built) std::fprintf(stderr, "build: %s\n", rig.error.c_str());
    assert_true(built);
    for (const auto& l : rig.boxes.master_loops()) assert_int_equal(l.config.period, 5 * rt::kMillisecond);
    for (const auto& l : rig.boxes.slave_loops()) assert_int_equal(l.config.period, 5 * rt::kMillisecond);

    const bool done = rig.run(60 * rt::kSecond);
    const world::DemoOperator& op = rig.boxes.demo();
    const auto& m = rig.monitor;
    std::printf("operator: %s after %.1f s, %d trials\n", op.phase_name(), rt::to_seconds(rig.runner.clock().now()),
                op.trials_done());
    assert_true(done);
    assert_int_equal(op.trials_done(), 1);
    const world::TrialResult& r = op.result(0);
    const double now_s = rt::to_seconds(rig.runner.clock().now());
    std::printf("trial: %s pc=%s K_s=%.1f k_p=%.0f deg/m squeezes=%d %.1f-%.1f s; max finger %.2f N (pre-contact "
                "%.2f N true), max F_m %.2f N\n",
                r.done ? "done" : "TIMEOUT", control::to_string(r.precontact), r.ks_paper, r.k_p / control::kRadPerDeg,
                r.squeezes, r.t_start, r.t_end, m.max_finger_force, m.max_true_precontact_force, m.max_f_m);
    // the operator's clock is the loops' (5 ms a tick), not 1 ms a tick: its trial ended (done or
    // at its 40 s time-out) a few seconds of virtual time before the script did
    assert_true(r.t_end <= now_s);
    assert_true(r.t_end > now_s - 10.0);
    assert_true(m.max_finger_force < 7.0 + 0.5);  // the grasp cap (§3.3) with the 1 kHz suite's margin
    assert_true(m.max_f_m <= 8.9);
}

// The grasp cap at the device boundary at the rt tier's 100 Hz and at 1 kHz: an operator who never
// feels the squeeze's turning force (f_squeeze above what the Falcon renders) presses the stiffest of
// Exp. 2's objects into the cap for every squeeze. The true force (the physics' drive torque / lever,
// its largest sub-step) stays under 7 N at both periods; the product's filtered view (a mean of the
// strain gauge, sigma 0.13 N) is printed: it passes 7 N by noise while the true force holds at
// 6.90 N (docs/mapping.md "The cap at every loop period"). Fails with the guard's position bound
// (angle + cap * compliance) removed: 7.35 N here at 1 kHz (bench-cap --f-squeeze 20, toy egg, worst
// of seeds 1-3: 7.55 N at 1 ms, 8.51 N at 10 ms; 24 December).
static void the_true_force_holds_the_grasp_cap_at_every_period(void**) {
    for (const char* period : {"", "period_us = 10000\n"}) {
        sys_test::Rig rig;
        rig.spec.demo.f_squeeze = 20.0;  // never felt: every squeeze runs into the cap
        assert_true(rig.build(R"(["toy-egg"])", 1, period, period));
        const bool done = rig.run(90 * rt::kSecond);
        double peak = 0.0;
        for (int d = 0; d < 3; ++d) {
            const auto* p = rig.boxes.slave_world().hand().hand().puck(d);
            assert_non_null(p);
            const double f = p->physics().state().peak_torque / control::kFingerLeverM;
            peak = f > peak ? f : peak;
        }
        std::printf("%s: true peak %.3f N, filtered view max %.3f N, trial %s\n", *period ? "100 Hz" : "1 kHz", peak,
                    rig.monitor.max_finger_force, done ? "done" : "not done");
        assert_true(done);
        assert_true(peak > 6.5);  // it did press into the cap, or this proves nothing
        assert_true(peak < 7.0);  // §3.3's grasp cap, at the device boundary, no margin
    }
}

// Each box's control loops are released after their device loop (app::control_phase), so that on
// two CPUs control reads the sample its device loop pushed that ms, and before hand-io's set-point
// release, so that slave control's set-points still leave in the same ms; at 1 kHz and at 5 ms.
// Until December 24 every loop was released at phase 0 (docs/performance.md §1, real time).
static void control_loops_follow_their_device_loop(void**) {
    for (const char* period : {"", "period_us = 5000\n"}) {
        sys_test::Rig rig;
        assert_true(rig.build(R"(["tennis-ball"])", 1, period, period));
        const auto m = rig.boxes.master_loops(), s = rig.boxes.slave_loops();
        assert_int_equal(m.size(), 2);
        assert_int_equal(s.size(), 3);
        const rt::Nanos tick = m[0].config.period;
        assert_string_equal(m[0].config.name.c_str(), "falcon-io");
        assert_string_equal(s[0].config.name.c_str(), "hand-io");
        assert_int_equal(m[0].config.phase, 0);
        assert_int_equal(s[0].config.phase, 0);
        const rt::Nanos setpoints = s[0].config.after_offset;
        assert_int_equal(setpoints, tick / 5);
        for (const rt::StepLoop* l : {&m[1], &s[1], &s[2]}) {  // master-link, slave-link, estimator
            assert_int_equal(l->config.phase, tick / 10);
            assert_true(l->config.phase > 0 && l->config.phase < setpoints);
        }
    }
}

// The loops' hand-offs reach the operator (issue 16): the control loops' counts of ticks that found
// no new device sample, and the device loops' of samples refused and set-point releases that found
// nothing new, are in the master and slave channels, equal to the loops' own counters. In lockstep
// the order is exact (device loop, control, hand-io's set-point release), so every one is 0 over
// a trial: a control loop reading the previous ms's sample is what made the haptic delay a tick
// longer in real time (docs/performance.md §1), and these are the fields that show it there.
static void the_hand_offs_reach_telemetry(void**) {
    sys_test::Rig rig;
    assert_true(rig.build(R"(["tennis-ball"])", 1));
    const sys_test::BoxTelemetry master(rig.master->control(), app::master_schema(), "master", "period-m");
    const sys_test::BoxTelemetry slave(rig.slave->control(), app::slave_schema(), "slave", "period-s");
    assert_true(rig.run(60 * rt::kSecond));  // the scripted operator's trial, pre-contact and squeezes
    assert_int_equal(rig.boxes.demo().trials_done(), 1);
    std::printf("master: stale_grip %.0f force_dropped %.0f io_samples_dropped %.0f io_force_timeouts %.0f\n",
                master.latest("stale_grip"), master.latest("force_dropped"), master.latest("io_samples_dropped"),
                master.latest("io_force_timeouts"));
    std::printf("slave: stale_hand %.0f setpoint_dropped %.0f estimator_dropped %.0f io_samples_dropped %.0f io_setpoints_missed %.0f\n",
                slave.latest("stale_hand"), slave.latest("setpoint_dropped"), slave.latest("estimator_dropped"),
                slave.latest("io_samples_dropped"), slave.latest("io_setpoints_missed"));
    assert_true(master.latest("stale_grip") == static_cast<double>(rig.master->control().counters().stale_grip));
    assert_true(slave.latest("stale_hand") == static_cast<double>(rig.slave->control().counters().stale_hand));
    const app::HandIoCounters& io = rig.slave->hand_io().counters();
    assert_true(slave.latest("io_setpoints_missed") <= static_cast<double>(io.setpoint_releases - io.setpoints));
    assert_true(io.setpoint_releases > 5000);
    for (const char* f : {"stale_grip", "force_dropped", "io_samples_dropped", "io_force_timeouts"})
        if (master.latest(f) != 0) fail_msg("master %s: %.0f, 0 expected in lockstep", f, master.latest(f));
    for (const char* f : {"stale_hand", "setpoint_dropped", "estimator_dropped", "io_samples_dropped", "io_setpoints_missed"})
        if (slave.latest(f) != 0) fail_msg("slave %s: %.0f, 0 expected in lockstep", f, slave.latest(f));
}

// link.lost_after counts loop periods (docs/config.md): at 100 Hz its 20 cycles are 200 ms. Until
// December 23 the endpoint kept its 1 ms default period whatever rt.period_us said, so the rt
// tier's 100 Hz link was lost after 20 ms, two of its ticks, and flapped: 773 sessions in one run.
static void the_loss_window_counts_periods(void**) {
    sys_test::Rig rig;
    assert_true(rig.build(R"(["tennis-ball"])", 1, "period_us = 10000\n", "period_us = 10000\n"));
    assert_int_equal(rig.master->link().loss_window(), 200 * rt::kMillisecond);
    assert_int_equal(rig.slave->link().loss_window(), 200 * rt::kMillisecond);
    assert_int_equal(rig.slave->link().config().period, 10 * rt::kMillisecond);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(loops_at_200_hz),
        cmocka_unit_test(the_true_force_holds_the_grasp_cap_at_every_period),
        cmocka_unit_test(control_loops_follow_their_device_loop),
        cmocka_unit_test(the_loss_window_counts_periods),
        cmocka_unit_test(the_hand_offs_reach_telemetry),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
