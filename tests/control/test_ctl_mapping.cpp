// k_p law (Eq. 9/14), clamps and ramp; Eq. (6) aggregation; Eq. (11) position mapping with the
// buttons, clutch and caps; Eq. (12) force feedback.
#include <cmath>

#include "control/force_map.hpp"
#include "control/kp.hpp"
#include "control/motion_map.hpp"
#include "control/stiffness.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop::control;

namespace {

constexpr double kDeg = kRadPerDeg;
bool near(double a, double b, double tol = 1e-9) { return std::fabs(a - b) <= tol; }

void eq14_worked_examples(void**) {
    const KpLaw law{MappingConfig{}};
    // k_p = 1.5 * (K_s - 400) + 400, deg/m, on paper-scale K_s
    assert_true(near(law.variable(400.0), 400.0 * kDeg));   // the median object keeps the default
    // round paper-scale values near the emulator's objects (k = 2.5, 3.2, 5.2, 6.8 N*m/rad^1.5)
    assert_true(near(law.variable(250.0), 175.0 * kDeg));   // plush doll: softer
    assert_true(near(law.variable(320.0), 280.0 * kDeg));   // ocean ball
    assert_true(near(law.variable(520.0), 580.0 * kDeg));   // tennis ball
    assert_true(near(law.variable(680.0), 820.0 * kDeg));   // toy egg: harder
    assert_true(near(law.constant(), 400.0 * kDeg));
    // Eq. (14)'s purpose: neighbouring objects' feedback stiffness K_m ~ k_p*K_s differ by > 70 %
    const double ks[] = {250.0, 320.0, 520.0, 680.0};
    for (int i = 0; i + 1 < 4; ++i) {
        const double a = law.variable(ks[i]) * ks[i], b = law.variable(ks[i + 1]) * ks[i + 1];
        assert_true((b - a) / a > 0.70);
    }
}

void kp_is_clamped(void**) {
    const KpLaw law{MappingConfig{}};
    assert_true(near(law.variable(100.0), 100.0 * kDeg));    // 1.5*100 - 200 = -50 -> kp_min
    assert_true(near(law.variable(1000.0), 1200.0 * kDeg));  // 1300 -> kp_max
    assert_true(near(law.variable(NAN), 400.0 * kDeg));      // no number: constant mapping
    KpScheduler s{MappingConfig{}, 1000.0};
    s.request(5000.0 * kDeg);
    assert_true(near(s.target(), 1200.0 * kDeg));
    s.request(-1.0);
    s.request(NAN);
    assert_int_equal(static_cast<int>(s.rejected_requests()), 2);
    assert_true(near(s.target(), 1200.0 * kDeg));
}

// Eq. (14) reaches k_p = 0 at K_s = 400 - 400/1.5 = 133.3 and is negative below (a very soft
// object, or a bad estimate): the clamp holds every K_s <= (kp_min - C)/alpha = 200 at kp_min, so
// k_p is never <= 0, monotone in K_s, and those objects differ to the operator through K_s only.
void eq14_nonpositive_region_is_clamped(void**) {
    const MappingConfig cfg;
    const KpLaw law{cfg};
    const double zero_at = -cfg.c_deg_per_m / cfg.alpha_deg_per_m;  // 133.3
    assert_true(near(zero_at, 400.0 - 400.0 / 1.5, 1e-9));
    const double floor_until = (cfg.kp_min_deg_per_m - cfg.c_deg_per_m) / cfg.alpha_deg_per_m;  // 200
    for (double ks : {-1000.0, -1.0, 0.0, 100.0, zero_at, 150.0, floor_until})
        assert_true(near(law.variable(ks), cfg.kp_min_deg_per_m * kDeg));
    assert_true(law.variable(floor_until + 1.0) > cfg.kp_min_deg_per_m * kDeg);
    double prev = 0.0;
    for (double ks = -200.0; ks <= 1500.0; ks += 0.5) {
        const double kp = law.variable(ks);
        assert_true(kp > 0.0);
        assert_true(kp >= prev);
        prev = kp;
    }
    // a lower floor moves the flat part, never to 0: the config refuses kp_min <= 0
    MappingConfig low;
    low.kp_min_deg_per_m = 10.0;
    assert_true(near(KpLaw{low}.variable(zero_at), 10.0 * kDeg));
    low.kp_min_deg_per_m = 0.0;
    assert_false(validate(low).empty());
    // the scheduler refuses a non-positive k_p outright (the guard refuses it again on the slave)
    KpScheduler s{cfg, 1000.0};
    s.request(0.0);
    assert_int_equal(static_cast<int>(s.rejected_requests()), 1);
}

void kp_ramps_between_grasps(void**) {
    KpScheduler s{MappingConfig{}, 1000.0};  // 0.5 s ramp
    assert_true(near(s.current(), 400.0 * kDeg));
    s.request(850.0 * kDeg);
    double prev = s.current(), max_step = 0.0;
    for (int i = 1; i <= 250; ++i) {
        const double kp = s.tick(false);
        assert_true(kp >= prev);
        max_step = std::fmax(max_step, kp - prev);
        prev = kp;
    }
    assert_true(near(s.current(), 625.0 * kDeg, 1e-9));  // halfway after half the ramp
    assert_true(near(max_step, 450.0 * kDeg / 500.0, 1e-12));  // never a step
    // a grasp begins: k_p holds for its whole duration
    for (int i = 0; i < 1000; ++i) assert_true(s.tick(true) == prev);
    assert_true(s.ramping());
    for (int i = 0; i < 250; ++i) s.tick(false);
    assert_true(near(s.current(), 850.0 * kDeg, 1e-9));
    assert_false(s.ramping());
    // and back down to the constant default after an aborted pre-contact
    s.request(400.0 * kDeg);
    for (int i = 0; i < 499; ++i) s.tick(false);
    assert_true(s.current() > 400.0 * kDeg);
    s.tick(false);
    assert_true(near(s.current(), 400.0 * kDeg, 1e-9));
}

// A finger's estimate as HcEstimator::estimate() reports it, with its own 1-sigma.
HcEstimate finger(double stiffness, double rel_std) {
    HcEstimate x;
    x.stiffness = stiffness;
    x.stiffness_rel_std = rel_std;
    x.target_rel_std = 0.05;
    x.usable = rel_std <= kUsableFactor * x.target_rel_std;
    x.converged = rel_std <= x.target_rel_std;
    return x;
}

void eq6_mean_of_contacting_fingers(void**) {
    const MappingConfig m;
    std::array<HcEstimate, kFingers> e{finger(3.7, 0.01), finger(4.2, 0.01), finger(4.7, 0.01)};
    ObjectStiffness s = aggregate_stiffness(e, {true, true, true}, m);
    assert_true(s.valid && s.fingers == 3);
    assert_true(near(s.ks_si, 4.2) && near(s.ks_paper, 400.0));  // the median object
    s = aggregate_stiffness(e, {true, false, true}, m);  // F2 never touched
    assert_true(s.fingers == 2 && near(s.ks_si, 4.2));
    e[2].usable = e[2].converged = false;                // F3 touched too briefly to count
    s = aggregate_stiffness(e, {true, true, true}, m);
    assert_true(s.fingers == 2 && near(s.ks_si, 3.95) && near(s.ks_paper, 3.95 * 400.0 / 4.2));
    e[0].stiffness = NAN;
    e[1].usable = e[1].converged = false;
    s = aggregate_stiffness(e, {true, true, true}, m);
    assert_false(s.valid);
    assert_int_equal(s.fingers, 0);
}

// The bar is on the object's K_s (the mean that sets k_p), not on each finger: three fingers at
// 6 % each (none converged alone, what a 2 N, 1 s hold leaves on the tennis ball) give a mean at
// 3.5 %, valid and from all three; the old per-finger rule had no finger to average and aborted.
// One finger at 6 % alone is not enough, and a finger just under the bar does not make the
// object's K_s its own value (that selection kept the fingers whose k came out high: +11.7 %).
void eq6_bar_on_the_mean(void**) {
    const MappingConfig m;
    std::array<HcEstimate, kFingers> e{finger(5.3, 0.06), finger(5.5, 0.06), finger(5.9, 0.06)};
    ObjectStiffness s = aggregate_stiffness(e, {true, true, true}, m);
    assert_true(s.valid);
    assert_int_equal(s.fingers, 3);
    assert_true(near(s.ks_si, 5.5666666666666667, 1e-12));
    assert_true(near(s.rel_std, 0.06 * std::sqrt(5.3 * 5.3 + 5.5 * 5.5 + 5.9 * 5.9) / 3.0 / s.ks_si, 1e-12));
    assert_true(s.rel_std < 0.04);
    s = aggregate_stiffness(e, {true, false, false}, m);  // one finger at 6 %: not converged
    assert_false(s.valid);
    assert_int_equal(s.fingers, 1);
    e[2] = finger(6.5, 0.049);                            // one just under the bar: still the mean
    s = aggregate_stiffness(e, {true, true, true}, m);
    assert_true(s.valid && s.fingers == 3 && near(s.ks_si, (5.3 + 5.5 + 6.5) / 3.0, 1e-12));
    e = {finger(5.3, 0.16), finger(5.5, 0.16), finger(5.9, 0.16)};  // beyond 3x the bar: no data yet
    s = aggregate_stiffness(e, {true, true, true}, m);
    assert_false(s.valid);
    assert_int_equal(s.fingers, 0);
}

GripInput grip(double z, double x = 0.0, std::array<bool, 4> b = {}) {
    GripInput g;
    g.x = x;
    g.z = z;
    g.buttons = b;
    return g;
}

const std::array<double, kFingers> kNoForce{0.0, 0.0, 0.0};
const std::array<bool, kFingers> kFree{true, true, true};

void eq11_and_the_clutch(void**) {
    MotionMapper mm{MappingConfig{}};
    const double kp = 400.0 * kDeg;
    mm.reset({0.0, 0.0, 0.0}, 0.0);
    mm.tick(grip(0.0), kp, kNoForce, kFree, 7.0);                         // anchor
    mm.tick(grip(0.0, 0.0, {true, false, false, false}), kp, kNoForce, kFree, 7.0);  // select F1
    mm.tick(grip(0.0), kp, kNoForce, kFree, 7.0);
    for (int i = 1; i <= 100; ++i) mm.tick(grip(0.0001 * i), kp, kNoForce, kFree, 7.0);  // 1 cm
    assert_true(near(mm.targets().finger[0], 4.0 * kDeg, 1e-9));  // Eq. (11): 400 deg/m * 0.01 m
    assert_true(mm.targets().finger[1] == 0.0 && mm.targets().finger[2] == 0.0);
    // clutch: release F1, move back 1 cm, take it again, move forward 1 cm: 8 deg in total
    mm.tick(grip(0.01, 0.0, {true, false, false, false}), kp, kNoForce, kFree, 7.0);
    assert_false(mm.targets().selected[0]);
    for (int i = 1; i <= 100; ++i) mm.tick(grip(0.01 - 0.0001 * i), kp, kNoForce, kFree, 7.0);
    assert_true(near(mm.targets().finger[0], 4.0 * kDeg, 1e-9));
    mm.tick(grip(0.0), kp, kNoForce, kFree, 7.0);
    mm.tick(grip(0.0, 0.0, {true, true, true, true}), kp, kNoForce, kFree, 7.0);  // F1 on, F2 F3 spread on
    mm.tick(grip(0.0), kp, kNoForce, kFree, 7.0);
    for (int i = 1; i <= 100; ++i) mm.tick(grip(0.0001 * i, 0.0001 * i), kp, kNoForce, kFree, 7.0);
    assert_true(near(mm.targets().finger[0], 8.0 * kDeg, 1e-9));
    assert_true(near(mm.targets().finger[1], 4.0 * kDeg, 1e-9));
    assert_true(near(mm.targets().spread, 4.0 * kDeg, 1e-9));  // Falcon x -> spread
    // opening past 0 and closing past 140 deg are clamped
    for (int i = 1; i <= 100; ++i) mm.tick(grip(0.01 - 0.0005 * i), kp, kNoForce, kFree, 7.0);
    assert_true(mm.targets().finger[0] == 0.0);
    MotionMapper big{MappingConfig{}};
    big.tick(grip(0.0, 0.0, {true, false, false, false}), 4000.0 * kDeg, kNoForce, kFree, 7.0);
    for (int i = 1; i <= 1000; ++i) big.tick(grip(0.0001 * i), 4000.0 * kDeg, kNoForce, kFree, 7.0);
    assert_true(near(big.targets().finger[0], 140.0 * kDeg, 1e-12));
}

void caps_and_coordination_stop_closing_only(void**) {
    MotionMapper mm{MappingConfig{}};
    const double kp = 400.0 * kDeg;
    mm.tick(grip(0.0, 0.0, {true, true, true, false}), kp, kNoForce, kFree, 7.0);
    // F1 at the grasp cap, F2 held by coordination, F3 free
    const std::array<double, kFingers> force{7.0, 1.0, 1.0};
    const std::array<bool, kFingers> may{true, false, true};
    for (int i = 1; i <= 100; ++i) mm.tick(grip(0.0001 * i), kp, force, may, 7.0);
    assert_true(mm.targets().finger[0] == 0.0 && mm.targets().finger[1] == 0.0);
    assert_true(near(mm.targets().finger[2], 4.0 * kDeg, 1e-9));
    assert_int_equal(static_cast<int>(mm.counters().force_stops), 100);
    // opening is always allowed
    for (int i = 1; i <= 50; ++i) mm.tick(grip(0.01 - 0.0001 * i), kp, force, may, 7.0);
    assert_true(near(mm.targets().finger[2], 2.0 * kDeg, 1e-9));
    // the pre-contact cap: 2.5 N stops a finger when the cap is 2 N
    const std::array<double, kFingers> f2{2.5, 2.5, 2.5};
    const double before = mm.targets().finger[2];
    for (int i = 1; i <= 50; ++i) mm.tick(grip(0.005 + 0.0001 * i), kp, f2, kFree, 2.0);
    assert_true(mm.targets().finger[2] == before);
}

void bad_grip_input_moves_nothing(void**) {
    MotionMapper mm{MappingConfig{}};
    const double kp = 400.0 * kDeg;
    mm.tick(grip(0.0, 0.0, {true, false, false, false}), kp, kNoForce, kFree, 7.0);
    mm.tick(grip(0.001), kp, kNoForce, kFree, 7.0);
    const double t = mm.targets().finger[0];
    mm.tick(grip(NAN), kp, kNoForce, kFree, 7.0);
    mm.tick(grip(0.05), kp, kNoForce, kFree, 7.0);  // first good sample after: new anchor
    assert_true(mm.targets().finger[0] == t);
    mm.tick(grip(0.09), kp, kNoForce, kFree, 7.0);  // 4 cm in 1 ms: glitch
    assert_true(mm.targets().finger[0] == t);
    mm.tick(grip(0.0901), NAN, kNoForce, kFree, 7.0);
    assert_true(mm.targets().finger[0] == t);
    mm.tick(grip(0.0902), -kp, kNoForce, kFree, 7.0);  // a negative k_p would invert the mapping
    assert_true(mm.targets().finger[0] == t);
    assert_int_equal(static_cast<int>(mm.counters().bad_input), 3);
    assert_int_equal(static_cast<int>(mm.counters().glitches), 1);
    const std::array<double, kFingers> nan_force{NAN, 0.0, 0.0};
    mm.tick(grip(0.0903), kp, nan_force, kFree, 7.0);  // anchor after the bad k_p
    mm.tick(grip(0.0904), kp, nan_force, kFree, 7.0);  // unknown force: treated as at the cap
    assert_true(mm.targets().finger[0] == t);
}

void eq12_force_feedback(void**) {
    ForceConfig limited;
    limited.falcon_force_limit_n = 8.9;  // what rt/config sets: the Falcon's maximum
    ForceMapper fm{limited, MappingConfig{}};
    FalconForce f = fm.tick({3.0, 6.0, 9.0});
    assert_true(near(f.f_m, 0.7 * 18.0 / 3.0));  // 4.2 N
    assert_true(near(f.fz, -4.2) && f.fx == 0.0 && f.fy == 0.0);
    f = fm.tick({7.0, 0.0, 0.0});  // one finger: still divided by 3 (Eq. 12)
    assert_true(near(f.f_m, 0.7 * 7.0 / 3.0));
    f = fm.tick({16.0, 14.0, 0.0});  // F_si clamped at 15 N
    assert_true(near(f.f_m, 0.7 * 29.0 / 3.0));
    assert_int_equal(static_cast<int>(fm.counters().finger_clamped), 1);
    f = fm.tick({20.0, 20.0, 20.0});  // 10.5 N -> Falcon limit
    assert_true(near(f.f_m, 8.9));
    assert_int_equal(static_cast<int>(fm.counters().falcon_limited), 1);
    f = fm.tick({-0.3, NAN, 3.0});  // offset below zero pulls nothing; NaN counted, ignored
    assert_true(near(f.f_m, 0.7));
    assert_int_equal(static_cast<int>(fm.counters().bad_input), 1);
    MappingConfig flipped;
    flipped.close_sign = -1.0;
    ForceMapper fm2{ForceConfig{}, flipped};
    assert_true(fm2.tick({3.0, 3.0, 3.0}).fz > 0.0);
    // K_m = k_f * k_p * K_s (Eq. 12 with Eq. 11), not (k_p / k_f) * K_s (Eq. 3): a linear object
    // of K_s = 20 N/rad at the joint seen through k_p = 400 deg/m
    const double kp = 400.0 * kDeg, ks = 20.0, dz = 0.01;
    const double finger_force = ks * kp * dz;  // N per rad times rad
    ForceMapper fm3{ForceConfig{}, MappingConfig{}};
    const double fmz = fm3.tick({finger_force, finger_force, finger_force}).f_m;
    assert_true(near(fmz / dz, 0.7 * kp * ks, 1e-9));
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(eq14_worked_examples),
        cmocka_unit_test(kp_is_clamped),
        cmocka_unit_test(eq14_nonpositive_region_is_clamped),
        cmocka_unit_test(kp_ramps_between_grasps),
        cmocka_unit_test(eq6_mean_of_contacting_fingers),
        cmocka_unit_test(eq6_bar_on_the_mean),
        cmocka_unit_test(eq11_and_the_clutch),
        cmocka_unit_test(caps_and_coordination_stop_closing_only),
        cmocka_unit_test(bad_grip_input_moves_nothing),
        cmocka_unit_test(eq12_force_feedback),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
