// The estimator against objects that do not share its assumptions (issue 11 §2): the experiment
// set (tools/deploy/objects-experiment.toml: n from 1.1 to 1.9, damping per object) through the
// whole rig, K_s per object with three estimator configurations, the bias against the truth in
// each one's measure. docs/estimator.md "Objects of other exponents, in the rig" has the figures.
#include <cmath>
#include <cstdio>

#include "tests/support/objects_file.hpp"
#include "tests/system/sys_rig.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;

namespace {

const char* const kNames[] = {"plush-doll", "ocean-ball", "tennis-ball", "toy-egg"};

// The truth in the estimator's measure: hc_k at the fixed n = 1.5 is the 1.5-equivalent k with the
// object's secant at tau_ref (what the operating point's stiffness is in that unit); secant: itself.
double truth(const hand_emu::HuntCrossley& o, bool secant, double tau_ref = 0.08) {
    const double x = std::pow(tau_ref / o.k, 1.0 / o.n);
    return secant ? tau_ref / x : tau_ref / std::pow(x, 1.5);
}

struct Case {
    const char* name;
    bool secant, bank;
};

// Mean |bias| over the four objects; prints one line per object.
double run_case(const Case& c, const hand_emu::ObjectTable& table, double* worst) {
    sys_test::Rig rig;
    rig.spec.demo.squeezes = 1;
    rig.spec.objects_file = test::source_tree() + "/tools/deploy/objects-experiment.toml";
    rig.spec.edit_slave = [c](config::TeleopConfig& cfg) {
        control::EstimatorConfig& e = cfg.control.estimator;
        e.measure = c.secant ? control::StiffnessMeasure::secant_at_torque : control::StiffnessMeasure::hc_k;
        if (c.bank) {  // the two banks are exclusive: the exponent bank takes the detector's contact angle
            e.exponent_mode = control::ExponentMode::estimated;
            e.onset_mode = control::OnsetMode::given;
        }
    };
    const bool built = rig.build(R"(["plush-doll", "ocean-ball", "tennis-ball", "toy-egg"])", 4);
    if (!built) std::fprintf(stderr, "build: %s\n", rig.error.c_str());
    assert_true(built);
    assert_true(rig.run(200 * rt::kSecond));
    double sum = 0.0;
    *worst = 0.0;
    for (int i = 0; i < 4; ++i) {
        const world::TrialResult& r = rig.boxes.demo().result(i);
        const hand_emu::HuntCrossley& o = test::object(kNames[i], table);
        const double t = truth(o, c.secant);
        double bias = r.ks_si / t - 1.0;
        std::printf("%-22s %-12s n=%.1f  K_s %.4f  truth %.4f  bias %+6.1f%%  %s\n", c.name, kNames[i], o.n, r.ks_si, t,
                    100 * bias, control::to_string(r.precontact));
        if (r.precontact != control::PreContactState::kp_set) bias = NAN;
        sum += std::isfinite(bias) ? std::fabs(bias) : 1.0;  // no estimate: counted as 100 %
        *worst = std::isfinite(bias) ? std::fmax(*worst, std::fabs(bias)) : 1.0;
    }
    return sum / 4;
}

}  // namespace

static void bias_with_and_without_the_exponent_bank(void**) {
    const hand_emu::ObjectTable table = test::load_object_file("tools/deploy/objects-experiment.toml");
    const Case cases[] = {
        {"n fixed 1.5, hc_k", false, false},
        {"n fixed 1.5, secant", true, false},
        {"n bank, secant", true, true},
    };
    double mean[3], worst[3];
    for (int i = 0; i < 3; ++i) {
        mean[i] = run_case(cases[i], table, &worst[i]);
        std::printf("%-22s mean |bias| %.1f%%, worst %.1f%%\n", cases[i].name, 100 * mean[i], 100 * worst[i]);
    }
    // Measured, not wished: the fixed n = 1.5 misreads these objects by up to a third (the doll too
    // stiff, the egg too soft: the set's range shrinks), and the exponent bank, which can only run
    // with the detector's contact angle (the banks are exclusive), is worse in the rig than that.
    assert_true(worst[0] > 0.20);
    assert_true(mean[2] > mean[0]);
}

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(bias_with_and_without_the_exponent_bank)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
