// Sensor faults of issue 15's fault matrix with both boxes in lockstep, injected in the emulated
// hand's pucks (the device boundary): F2's strain gauge freezes before the pre-contact, F2's
// encoders jump by 0.5 rad mid-squeeze. The invariants: the true finger force (the physics' joint
// torque) stays inside the caps, no set-point moves faster than the guard's rate, the estimator
// fits nothing from a frozen reading, and the driver counts each fault.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

#include "drivers/barrett/convert.hpp"
#include "rt/app/telemetry.hpp"
#include "tests/system/sys_rig.hpp"
#include "tests/system/box_telemetry.hpp"  // after the product headers: cmocka defines fail()
#include "tests/support/cmocka.hpp"

using namespace teleop;
using sys_test::run_until;

namespace {

constexpr int kVictim = 1;  // F2

// Every tick after both boxes: the largest step of any applied set-point (rad per tick).
struct StepWatch final : rt::Step {
    const app::SlaveView* view = nullptr;
    std::array<double, 4> last{};
    bool have = false;
    double max_step = 0.0;
    void step(rt::Nanos) noexcept override {
        if (view->state == link::SlaveState::kFollowing || view->state == link::SlaveState::kPreContact ||
            view->state == link::SlaveState::kGrasping) {
            for (int i = 0; i < 4; ++i) {
                const double d = std::fabs(view->applied[static_cast<std::size_t>(i)] - last[static_cast<std::size_t>(i)]);
                if (have && d > max_step) max_step = d;
            }
            have = true;
        } else {
            have = false;
        }
        last = view->applied;
    }
};

hand_emu::PuckEmu& victim(sys_test::Rig& rig) { return *rig.boxes.slave_world().hand().hand().puck(kVictim); }

// The slave's control channel, read back as any telemetry reader would: the driver's
// sensor-fault counters reach the operator there (and in the exit summary).
sys_test::BoxTelemetry slave_telemetry(sys_test::Rig& rig, const char* what) {
    return sys_test::BoxTelemetry(rig.slave->control(), app::slave_schema(), "slave", std::string("sf-") + what);
}

}  // namespace

// F2's gauge freezes as the pre-contact begins, before the finger touches the tennis ball: its
// estimator is fed nothing (every frozen sample is refused as bad input), the trial's K_s comes
// from the other fingers or not at all, and the true force stays inside the caps, F2's included.
static void a_frozen_gauge_fits_nothing_and_the_cap_holds(void**) {
    sys_test::Rig rig;
    assert_true(rig.build(R"(["tennis-ball"])", 1));
    const sys_test::BoxTelemetry tm = slave_telemetry(rig, "gauge");
    const world::DemoOperator& op = rig.boxes.demo();
    assert_true(run_until(rig, 30 * rt::kSecond, [&] { return std::string(op.phase_name()) == "approach"; }));
    victim(rig).freeze_strain(true);
    rig.runner.run_for(100 * rt::kMillisecond);  // the driver's 25 identical replies, and a margin
    const control::EstimatorCounters e0 = rig.slave->estimator().finger(kVictim).counters();
    const bool done = rig.run(60 * rt::kSecond);
    const control::EstimatorCounters& e = rig.slave->estimator().finger(kVictim).counters();
    const auto& m = rig.monitor;
    const app::SlaveView& s = rig.slave->control().view();
    std::printf("frozen F2 gauge: trial %s (%s, K_s %.1f); F2 estimator updates +%llu, bad input +%llu; "
                "stiffness fingers %d confidence %.2f; stuck counted %llu; max true force %.2f N, pre-contact %.2f N\n",
                done ? "done" : "NOT done", op.trials_done() > 0 ? control::to_string(op.result(0).precontact) : "-",
                op.trials_done() > 0 ? op.result(0).ks_paper : 0.0, static_cast<unsigned long long>(e.updates - e0.updates),
                static_cast<unsigned long long>(e.bad_input - e0.bad_input), s.stiffness.fingers, s.stiffness.confidence,
                static_cast<unsigned long long>(rig.slave->hand().counters().strain_stuck[kVictim]),
                m.max_true_torque / 0.05, m.max_true_precontact_force);
    // the caps first: before the fix the guard took the frozen force for the truth, and F2
    // pushed the ball with 5.6 N in the pre-contact (cap 2 N)
    assert_true(m.max_true_torque / 0.05 < 7.5);
    assert_true(m.max_true_precontact_force < 2.5);
    assert_int_equal(rig.slave->hand().counters().strain_stuck[kVictim], 1);
    assert_int_equal(e.updates, e0.updates);  // nothing fitted from the frozen reading
    assert_true(e.bad_input > e0.bad_input);  // refused, counted
    // and the count reaches the operator: the slave's telemetry, that finger only
    std::printf("telemetry: strain_stuck1..3 %.0f %.0f %.0f\n", tm.latest("strain_stuck1"), tm.latest("strain_stuck2"),
                tm.latest("strain_stuck3"));
    assert_true(tm.latest("strain_stuck2") == 1);
    assert_true(tm.latest("strain_stuck1") == 0 && tm.latest("strain_stuck3") == 0);
    rig.slave->control().attach_telemetry(nullptr, nullptr);
}

// Mid-squeeze F2's encoders jump 0.5 rad closed: the driver counts it once, no applied set-point
// moves more than the guard's rate allows in a tick, and the true force stays inside the caps
// (the gauges still read: the guard's force rule holds the finger at the cap).
static void an_encoder_jump_moves_no_setpoint_faster_than_the_guard(void**) {
    sys_test::Rig rig;
    assert_true(rig.build(R"(["tennis-ball"])", 1));
    const sys_test::BoxTelemetry tm = slave_telemetry(rig, "jump");
    StepWatch watch;
    watch.view = &rig.slave->control().view();
    rig.runner.add(watch, rt::kMillisecond, 0, -3, "step-watch");
    const world::DemoOperator& op = rig.boxes.demo();
    const app::MasterView& mv = rig.master->control().view();
    assert_true(run_until(rig, 30 * rt::kSecond, [&] { return std::string(op.phase_name()) == "squeeze-in" && mv.f_m > 1.0; }));
    const double max_step_before = watch.max_step;
    victim(rig).offset_encoders(static_cast<std::int32_t>(std::lround(0.5 * barrett::kSecondaryCountsPerRad)));
    rig.runner.run_for(2 * rt::kSecond);
    const double rate_step = 4.38e-3;  // the fastest axis's rate (the spread's MV) in one tick
    const auto& m = rig.monitor;
    std::printf("encoder jump F2 +0.5 rad: jumps counted %llu; largest set-point step %.4f rad/tick (before the "
                "jump %.4f, rate limit %.4f); max true force %.2f N; hand %s\n",
                static_cast<unsigned long long>(rig.slave->hand().counters().position_jumps[kVictim]), watch.max_step,
                max_step_before, rate_step, m.max_true_torque / 0.05, barrett::to_string(rig.slave->hand().state()));
    assert_int_equal(rig.slave->hand().counters().position_jumps[kVictim], 1);
    assert_true(watch.max_step <= rate_step + 1e-9);
    assert_true(m.max_true_torque / 0.05 < 7.5);
    std::printf("telemetry: position_jumps1..3, spread %.0f %.0f %.0f %.0f\n", tm.latest("position_jumps1"),
                tm.latest("position_jumps2"), tm.latest("position_jumps3"), tm.latest("position_jumps_spread"));
    assert_true(tm.latest("position_jumps2") == 1);
    assert_true(tm.latest("position_jumps1") == 0 && tm.latest("position_jumps3") == 0 && tm.latest("position_jumps_spread") == 0);
    rig.slave->control().attach_telemetry(nullptr, nullptr);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_frozen_gauge_fits_nothing_and_the_cap_holds),
        cmocka_unit_test(an_encoder_jump_moves_no_setpoint_faster_than_the_guard),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
