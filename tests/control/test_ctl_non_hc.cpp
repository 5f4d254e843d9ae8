// Objects that are not Hunt-Crossley (the fault matrix's estimator rows, docs/faults.md): the
// product's estimator (default EstimatorConfig) fed a pre-contact on a rigid wall (the torque rises
// while the joint barely moves: the finger's own compliance and the encoder's quantisation) and on
// a stick-slip surface (the joint sticks, the torque builds, it slips and the torque drops). Eq. (5)
// fits neither, so K_s must come with a low confidence (below 0.5, the converged threshold, so the
// master's Eq. (9) ignores it) rather than a confident wrong number. Seeded noise; prints the figures.
#include <cmath>
#include <cstdio>
#include <random>

#include "control/hc_estimator.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop::control;

namespace {

constexpr double kContact = 0.5;  // rad
constexpr int kTicks = 400;       // 0.4 s of 1 kHz ticks in contact

template <class Profile>
HcEstimate run(const char* label, Profile profile, unsigned seed) {
    const EstimatorConfig cfg;
    assert_true(validate(cfg).empty());
    HcEstimator est(cfg);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> torque_noise(0.0, 0.02);  // the strain gauge's sigma
    for (int i = 0; i < 20; ++i) est.tick(kContact - 0.01 * (20 - i) / 20.0, torque_noise(rng));
    est.begin_contact(kContact);
    for (int i = 0; i < kTicks; ++i) {
        double angle = 0, torque = 0;
        profile(i, &angle, &torque);
        est.tick(angle, torque + torque_noise(rng));
    }
    const HcEstimate e = est.estimate();
    std::printf("non-HC: %-10s seed %u: stiffness %.4g rel_std %.3g confidence %.3f converged %d usable %d updates %d\n",
                label, seed, e.stiffness, e.stiffness_rel_std, e.confidence, e.converged, e.usable, e.updates);
    return e;
}

// Quantised like the hand's inner-link encoder (81 487 counts/rad).
double quantised(double rad) { return std::round(rad * 81487.0) / 81487.0; }

}  // namespace

static void a_rigid_wall_gets_low_confidence(void**) {
    for (unsigned seed = 1; seed <= 5; ++seed) {
        const HcEstimate e = run("rigid wall", [](int i, double* a, double* t) {
            *t = 0.8 * i / kTicks;                          // the motor pushes harder
            *a = quantised(kContact + 4e-4 * *t);           // the wall does not move: link compliance only
        }, seed);
        assert_true(e.confidence < 0.5);
        assert_false(e.converged);
    }
}

static void stick_slip_gets_low_confidence(void**) {
    for (unsigned seed = 1; seed <= 5; ++seed) {
        const HcEstimate e = run("stick-slip", [](int i, double* a, double* t) {
            const int phase = i % 40, slips = i / 40;      // 35 ms stuck, 5 ms slipping
            const double base = 0.012 * slips;
            *a = quantised(kContact + base + (phase < 35 ? 0.0 : 0.012 * (phase - 34) / 6.0));
            *t = phase < 35 ? 0.05 + 0.35 * phase / 35.0 : 0.4 - 0.3 * (phase - 34) / 6.0;
        }, seed);
        assert_true(e.confidence < 0.5);
        assert_false(e.converged);
    }
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_rigid_wall_gets_low_confidence),
        cmocka_unit_test(stick_slip_gets_low_confidence),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
