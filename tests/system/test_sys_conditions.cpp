// Both conditions of the paper end to end in lockstep (issue 11 §2): the constant mapping exactly as
// §4.2.2 ran it (k_p = 400 deg/m, no pre-contact), Exp. 1's explicit k_p per presentation (the
// experimenter's `kp X`), the variable mapping beside them, the per-trial plan set while the rig runs,
// and the rig's speed.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "control/kp.hpp"
#include "tests/system/sys_rig.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;
using world::Condition;
using world::TrialPlan;

namespace {

void print_trial(int i, const world::TrialResult& r) {
    std::printf("trial %d: %s %s k_p=%.0f deg/m pc=%s K_m felt %.1f N/m (product %.1f) F@10mm %.2f N squeezes %d (%d fitted)",
                i, r.done ? "done" : "TIMEOUT", world::to_string(r.plan.condition), r.k_p / control::kRadPerDeg,
                control::to_string(r.precontact), r.k_m, r.k_m_product, r.f_at_d, r.squeezes, r.fitted);
    for (int s = 0; s < r.squeezes && s < world::kMaxSqueezes; ++s) std::printf(" %.2fs", r.squeeze_s[static_cast<std::size_t>(s)]);
    std::printf("\n");
}

void run_plan(sys_test::Rig& rig, rt::Nanos limit) {
    const world::RigRunStats st = rig.boxes.run(rig.runner, limit);
    std::printf("rig: %.1f s simulated in %.2f s CPU (%.1f x)\n", st.simulated_s, st.cpu_s, st.speed());
    const world::DemoOperator& op = rig.boxes.demo();
    for (int i = 0; i < op.trials_done(); ++i) print_trial(i, op.result(i));
    assert_true(st.finished);
}

}  // namespace

// §4.2.2's constant condition: no pre-contact at all, k_p = 400 deg/m, and still every object is
// placed and squeezed (the world swaps the object when the hand opened, not at a pre-contact).
static void constant_condition_has_no_precontact(void**) {
    sys_test::Rig rig;
    rig.spec.demo.plan[0].condition = Condition::kConstant;
    rig.spec.demo.plan[1].condition = Condition::kConstant;
    const bool built = rig.build(R"(["tennis-ball", "toy-egg"])", 2);
    if (!built) std::fprintf(stderr, "build: %s\n", rig.error.c_str());
    assert_true(built);
    run_plan(rig, 120 * rt::kSecond);
    const world::DemoOperator& op = rig.boxes.demo();
    assert_int_equal(op.trials_done(), 2);
    assert_int_equal(rig.master->control().counters().precontacts, 0);
    assert_int_equal(rig.slave->control().counters().precontacts, 0);
    assert_int_equal(rig.boxes.slave_world().placed(), 2);
    for (int i = 0; i < 2; ++i) {
        const world::TrialResult& r = op.result(i);
        assert_true(r.done);
        assert_true(r.plan.condition == Condition::kConstant);
        assert_true(std::fabs(r.k_p / control::kRadPerDeg - 400.0) < 0.5);
        assert_int_equal(r.squeezes, 3);
        assert_true(r.fitted >= 2);
        for (int s = 0; s < 3; ++s) assert_true(r.squeeze_s[static_cast<std::size_t>(s)] > 0.1);
    }
    assert_false(rig.master->control().variable_mapping());
    // the same k_p on both: the harder object is felt harder (K_s 533 -> 695 on the paper's scale)
    assert_true(op.result(1).k_m > op.result(0).k_m);
}

// Exp. 1's presentations: one object, k_p chosen per trial by the experimenter's `kp X`; with K_s
// fixed the felt stiffness follows k_p (Eq. 13: dK_m/K_m = dk_p/k_p).
static void explicit_kp_per_trial(void**) {
    sys_test::Rig rig;
    const double kp[] = {400.0, 560.0, 680.0};
    for (int i = 0; i < 3; ++i) rig.spec.demo.plan[static_cast<std::size_t>(i)] = TrialPlan{Condition::kConstant, kp[i]};
    const bool built = rig.build(R"(["ocean-ball", "ocean-ball", "ocean-ball"])", 3);
    assert_true(built);
    run_plan(rig, 150 * rt::kSecond);
    const world::DemoOperator& op = rig.boxes.demo();
    for (int i = 0; i < 3; ++i) {
        const world::TrialResult& r = op.result(i);
        assert_true(r.done);
        assert_true(std::fabs(r.k_p / control::kRadPerDeg - kp[i]) < 0.5);
        assert_true(r.fitted >= 2);
        if (i > 0) assert_true(r.k_m > op.result(i - 1).k_m);
    }
    const double ratio = op.result(2).k_m / op.result(0).k_m;
    std::printf("felt K_m at 680 / at 400 deg/m: %.3f (k_p ratio 1.700)\n", ratio);
    assert_true(std::fabs(ratio - 1.7) < 0.25 * 1.7);
    assert_int_equal(rig.master->control().counters().precontacts, 0);
}

// Variable, constant, variable on the same objects, the third trial's plan set while the rig runs
// (as an adaptive procedure does), and five squeezes per trial.
static void mixed_plan_set_while_running(void**) {
    sys_test::Rig rig;
    rig.spec.demo.squeezes = 5;
    rig.spec.demo.plan[1].condition = Condition::kConstant;
    const bool built = rig.build(R"(["tennis-ball", "tennis-ball", "tennis-ball"])", 3);
    assert_true(built);
    bool set = false, late = true;
    const world::RigRunStats st = rig.boxes.run(rig.runner, 150 * rt::kSecond, [&](int done, world::DemoOperator& op) {
        if (done == 0) set = op.set_plan(2, TrialPlan{Condition::kConstant, 520.0});
        if (done == 1) late = op.set_plan(1, TrialPlan{});  // trial 1 is over: refused
    });
    std::printf("rig: %.1f s simulated in %.2f s CPU (%.1f x)\n", st.simulated_s, st.cpu_s, st.speed());
    const world::DemoOperator& op = rig.boxes.demo();
    for (int i = 0; i < op.trials_done(); ++i) print_trial(i, op.result(i));
    assert_true(st.finished);
    assert_true(set);
    assert_false(late);
    assert_true(op.result(0).precontact == control::PreContactState::kp_set);
    assert_true(op.result(1).plan.condition == Condition::kConstant);
    assert_true(op.result(2).plan.condition == Condition::kConstant);
    assert_true(std::fabs(op.result(2).k_p / control::kRadPerDeg - 520.0) < 0.5);
    assert_int_equal(rig.master->control().counters().precontacts, 1);
    for (int i = 0; i < 3; ++i) assert_int_equal(op.result(i).squeezes, 5);
    assert_true(st.speed() > 1.0);
}

// A session that decides each trial after the last (teleop-experiment's SessionRig): the run
// stops when a trial is over; while the hand is still opening, the next trial's plan is accepted
// (its own squeeze count) and the experimenter swaps the object for the one the procedure chose:
// the same doll again (Exp. 1's staircase: a finger may still rest on it when the trial ends),
// then the egg, which the trial list does not have.
static void session_plan_and_swap_after_trial(void**) {
    sys_test::Rig rig;
    rig.spec.demo.plan[0] = TrialPlan{Condition::kConstant, 400.0};
    const bool built = rig.build(R"(["plush-doll"])", 3);
    assert_true(built);
    world::DemoOperator& op = rig.boxes.demo();
    const char* swap[] = {"plush-doll", "toy-egg"};
    for (int t = 1; t <= 2; ++t) {
        const world::RigRunStats st = rig.boxes.run(rig.runner, 60 * rt::kSecond, {}, 10 * rt::kMillisecond, t);
        assert_int_equal(op.trials_done(), t);
        assert_false(st.finished);
        TrialPlan next{Condition::kConstant, 400.0};
        next.squeezes = t == 1 ? 2 : 4;
        assert_true(op.set_plan(t, next));
        assert_false(rig.boxes.slave_world().swap_object("no-such-object"));
        assert_true(rig.boxes.slave_world().swap_object(swap[t - 1]));
    }
    const world::RigRunStats st = rig.boxes.run(rig.runner, 60 * rt::kSecond);
    for (int i = 0; i < op.trials_done(); ++i) print_trial(i, op.result(i));
    assert_true(st.finished);
    for (int i = 0; i < 3; ++i) assert_true(op.result(i).done);
    assert_int_equal(op.result(0).squeezes, 3);
    assert_int_equal(op.result(1).squeezes, 2);
    assert_int_equal(op.result(2).squeezes, 4);
    assert_true(op.result(1).fitted >= 1 && op.result(2).fitted >= 1);
    // the doll again (the same felt stiffness within 20 %), then the egg: not the doll, not nothing
    assert_true(std::fabs(op.result(1).k_m / op.result(0).k_m - 1.0) < 0.2);
    assert_true(op.result(2).k_m > 1.3 * op.result(0).k_m);
    assert_int_equal(rig.boxes.slave_world().placed(), 3);
    assert_int_equal(rig.master->control().counters().precontacts, 0);
}

// The plush doll under Eq. (14) (k_p about 150 deg/m): the first squeeze starts where the
// pre-contact's release left the grip and used to run out of travel before the turning force,
// so its "felt K_m" was the first millimetres of contact (2-54 N/m against 43-49 for the others,
// seeds 1-3). Now such a squeeze is done again from the back; every squeeze is a full one.
static void doll_squeezes_are_full_after_precontact(void**) {
    for (unsigned seed : {1u, 2u}) {
        sys_test::Rig rig;
        rig.spec.demo.squeezes = 4;
        assert_true(rig.build(R"(["plush-doll"])", 1, "", "", seed));
        run_plan(rig, 90 * rt::kSecond);
        const world::TrialResult& r = rig.boxes.demo().result(0);
        assert_true(r.done);
        assert_int_equal(r.fitted, 4);
        std::array<double, 4> k{};
        for (int i = 0; i < 4; ++i) k[static_cast<std::size_t>(i)] = r.felt[static_cast<std::size_t>(i)].k_m;
        std::sort(k.begin(), k.end());
        const double median = 0.5 * (k[1] + k[2]);
        for (int i = 0; i < 4; ++i) {
            const double ki = r.felt[static_cast<std::size_t>(i)].k_m;
            std::printf("seed %u squeeze %d: K_m %.1f N/m (median %.1f)\n", seed, i + 1, ki, median);
            assert_true(std::fabs(ki / median - 1.0) < 0.25);
        }
    }
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(constant_condition_has_no_precontact),
        cmocka_unit_test(explicit_kp_per_trial),
        cmocka_unit_test(mixed_plan_set_while_running),
        cmocka_unit_test(session_plan_and_swap_after_trial),
        cmocka_unit_test(doll_squeezes_are_full_after_precontact),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
