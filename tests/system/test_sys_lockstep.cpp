// The whole rig in lockstep: the scripted operator runs the paper's Exp. 2 protocol on the four
// objects (pre-contact, K_s, k_p by Eq. 14, three squeezes) over the in-memory link.
#include <cmath>
#include <cstdio>

#include "control/config.hpp"

#include "tests/support/objects_file.hpp"
#include "tests/system/sys_rig.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;

// How far the TRUE pre-contact force (the emulated hand's joint torque / lever) may go over the 2 N
// cap: the bound docs/mapping.md states. Measured 1.96-1.97 N over seeds 1-20 (was 2.20-2.40 N).
constexpr double kPreContactOvershootN = 0.10;

static void exp2_four_objects(void**) {
    sys_test::Rig rig;
    const bool built = rig.build(R"(["plush-doll", "ocean-ball", "tennis-ball", "toy-egg"])", 4);
    if (!built) std::fprintf(stderr, "build: %s\n", rig.error.c_str());
    assert_true(built);
    const bool done = rig.run(200 * rt::kSecond);
    const world::DemoOperator& op = rig.boxes.demo();
    std::printf("operator: %s after %.1f s, %d trials\n", op.phase_name(),
                rt::to_seconds(rig.runner.clock().now()), op.trials_done());
    for (int i = 0; i < op.trials_done(); ++i) {
        const world::TrialResult& r = op.result(i);
        std::printf("trial %d: %s pc=%s abort=%s K_s=%.1f (si %.3f conf %.2f) k_p=%.0f deg/m K_m=%.1f N/m "
                    "attempts=%d squeezes=%d (%d fitted) maxF=%.2f N maxFm=%.2f N  %.1f-%.1f s\n",
                    i, r.done ? "done" : "TIMEOUT", control::to_string(r.precontact), control::to_string(r.abort),
                    r.ks_paper, r.ks_si, r.ks_confidence, r.k_p / control::kRadPerDeg, r.k_m, r.attempts, r.squeezes, r.fitted,
                    r.max_finger_force, r.max_f_m, r.t_start, r.t_end);
    }
    assert_true(done);
    assert_int_equal(op.trials_done(), 4);
    // truth in the estimator's measure (hc_k, n fixed at the library's 1.5) and the paper scale
    const char* names[] = {"plush-doll", "ocean-ball", "tennis-ball", "toy-egg"};
    const control::MappingConfig mapping;
    for (int i = 0; i < 4; ++i) {
        const world::TrialResult& r = op.result(i);
        const double truth = mapping.ks_to_paper(test::object(names[i]).k);
        std::printf("trial %d: K_s %.1f, truth %.1f, error %+.1f%%\n", i, r.ks_paper, truth, 100 * (r.ks_paper - truth) / truth);
        assert_true(r.done);
        assert_true(r.precontact == control::PreContactState::kp_set);
        assert_int_equal(r.squeezes, 3);
        assert_true(r.fitted >= 2);  // the felt K_m needs a clean loading run; a hard object can overshoot one
        assert_true(std::fabs(r.ks_paper - truth) < 0.10 * truth);
        if (i > 0) assert_true(r.k_p > op.result(i - 1).k_p);  // Eq. (14): stiffer object, larger k_p
    }
    const auto& m = rig.monitor;
    const control::GuardCounters& g = rig.slave->control().guard();
    std::printf("true pre-contact max at %.3f s\n", m.t_max_true_precontact);
    std::printf("guard: force cap %llu, coordination %llu, range %llu, rate %llu, rejected %llu\n",
                static_cast<unsigned long long>(g.force_cap), static_cast<unsigned long long>(g.coordination),
                static_cast<unsigned long long>(g.range), static_cast<unsigned long long>(g.rate),
                static_cast<unsigned long long>(g.rejected));
    std::printf("max finger force %.2f N (pre-contact %.2f N measured, %.2f N true), max F_m %.2f N, max true joint torque %.3f N*m\n",
                m.max_finger_force, m.max_precontact_force, m.max_true_precontact_force, m.max_f_m, m.max_true_torque);
    // the caps (§2.2, §3.1) with the filtered force's noise and one tick of closing as margin
    assert_true(m.max_finger_force < 7.0 + 0.5);
    assert_true(m.max_precontact_force < 3.0);       // the pre-contact's abort level: never reached
    assert_true(m.max_true_precontact_force <= 2.0 + kPreContactOvershootN);  // the physics: the 2 N cap holds at the hand
    assert_true(m.max_f_m <= 8.9);
}

// The pre-contact cap at the hand over 20 seeds: the stiffest object (the fastest force rise), one
// trial each, only the pre-contact's true force asserted.
static void precontact_cap_over_seeds(void**) {
    double worst = 0.0;
    for (unsigned seed = 1; seed <= 20; ++seed) {
        sys_test::Rig rig;
        const bool built = rig.build(R"(["toy-egg"])", 1, "", "", seed);
        if (!built) std::fprintf(stderr, "build: %s\n", rig.error.c_str());
        assert_true(built);
        rig.run(30 * rt::kSecond);
        const double f = rig.monitor.max_true_precontact_force;
        std::printf("seed %2u: pre-contact true force max %.3f N (filtered %.3f N)\n", seed, f, rig.monitor.max_precontact_force);
        assert_true(rig.slave->control().counters().precontacts >= 1);
        assert_true(f > 1.0);  // the pre-contact did load the object
        worst = f > worst ? f : worst;
    }
    std::printf("pre-contact true force over 20 seeds: max %.3f N (cap 2 N + %.2f N)\n", worst, kPreContactOvershootN);
    assert_true(worst <= 2.0 + kPreContactOvershootN);
}

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(exp2_four_objects), cmocka_unit_test(precontact_cap_over_seeds)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
