// Defaults are the paper's numbers and valid; every bad value gets a message naming its field.
#include <cmath>
#include <cstring>
#include <string>

#include "control/config.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop::control;

namespace {

void names(const std::string& msg, const char* field) {
    if (msg.find(field) == std::string::npos) fail_msg("message '%s' does not name '%s'", msg.c_str(), field);
}

void defaults_are_the_papers(void**) {
    const ControlConfig c;
    assert_true(validate(c).empty());
    assert_int_equal(c.estimator.update_period_ticks, 10);  // 10 ms step (§2.2)
    assert_true(c.estimator.forgetting == 1.0 && c.estimator.k0 == 1.0 && c.estimator.lambda0 == 1.0);
    assert_true(c.mapping.kp_constant_deg_per_m == 400.0);
    assert_true(c.mapping.alpha_deg_per_m == 1.5 && c.mapping.c_deg_per_m == -200.0);  // Eq. (14)
    assert_true(c.force.k_f == 0.7 && c.force.finger_force_clamp_n == 15.0);          // Eq. (12)
    assert_true(c.force.grasp_cap_n == 7.0 && c.force.precontact_cap_n == 2.0);
    assert_true(c.precontact.hold_s == 1.0);
    assert_int_equal(bank_size(c.estimator), 19);  // the onset bank: -0.01 .. 0.08 rad by 5 mrad
    EstimatorConfig e;
    e.onset_mode = OnsetMode::given;
    assert_int_equal(bank_size(e), 1);               // the paper: one filter per finger
    e.exponent_mode = ExponentMode::estimated;
    assert_int_equal(bank_size(e), 19);              // n 0.8 .. 2.6 by 0.1
}

void conversions_in_one_place(void**) {
    MappingConfig m;
    assert_true(std::fabs(m.kp_constant() - 400.0 * 3.14159265358979 / 180.0) < 1e-9);  // rad/m
    assert_true(std::fabs(m.ks_to_paper(4.2) - 400.0) < 1e-9);
    assert_true(std::fabs(m.ks_from_paper(m.ks_to_paper(2.37)) - 2.37) < 1e-12);
}

void bad_values_are_named(void**) {
    { EstimatorConfig c; c.update_period_ticks = 0; names(validate(c), "estimator.update_period_ticks"); }
    { EstimatorConfig c; c.forgetting = 1.2; names(validate(c), "estimator.forgetting"); }
    { EstimatorConfig c; c.p0 = -1; names(validate(c), "estimator.p0"); }
    { EstimatorConfig c; c.p_trace_max = c.p0; names(validate(c), "estimator.p_trace_max"); }
    { EstimatorConfig c; c.exponent_mode = ExponentMode::estimated; c.onset_mode = OnsetMode::given; c.n_step = 0.01; names(validate(c), "estimator.n_step"); }
    { EstimatorConfig c; c.exponent_mode = ExponentMode::estimated; c.onset_mode = OnsetMode::given; c.n_max = c.n_min; names(validate(c), "estimator.n_max"); }
    { EstimatorConfig c; c.replay_ticks = 5000; names(validate(c), "estimator.replay_ticks"); }
    { EstimatorConfig c; c.exponent_mode = ExponentMode::estimated; names(validate(c), "estimator.onset_mode"); }
    { EstimatorConfig c; c.onset_offset_step = 0.001; names(validate(c), "estimator.onset_offset_step"); }
    { EstimatorConfig c; c.onset_offset_min = 0.01; names(validate(c), "estimator.onset_offset_min"); }
    { EstimatorConfig c; c.onset_offset_max = -0.02; names(validate(c), "estimator.onset_offset_max"); }
    { EstimatorConfig c; c.k0 = NAN; names(validate(c), "estimator.k0"); }
    { EstimatorConfig c; c.velocity_window = 1; names(validate(c), "estimator.velocity_window"); }
    { EstimatorConfig c; c.secant_torque = 0; names(validate(c), "estimator.secant_torque"); }
    { ContactConfig c; c.off_torque = c.on_torque; names(validate(c), "contact.off_torque"); }
    { ContactConfig c; c.filter_window = 0; names(validate(c), "contact.filter_window"); }
    { MappingConfig c; c.kp_max_deg_per_m = 50; names(validate(c), "mapping.kp_max_deg_per_m"); }
    { MappingConfig c; c.kp_constant_deg_per_m = 2000; names(validate(c), "mapping.kp_constant_deg_per_m"); }
    { MappingConfig c; c.ks_paper_per_si = 0; names(validate(c), "mapping.ks_paper_per_si"); }
    { MappingConfig c; c.close_sign = 0.5; names(validate(c), "mapping.close_sign"); }
    { MappingConfig c; c.finger_max_deg = 150; names(validate(c), "mapping.finger_max_deg"); }
    { ForceConfig c; c.falcon_force_limit_n = 0; names(validate(c), "force.falcon_force_limit_n"); }
    { ForceConfig c; c.grasp_cap_n = 20; names(validate(c), "force.grasp_cap_n"); }
    { ForceConfig c; c.precontact_cap_n = 8; names(validate(c), "force.precontact_cap_n"); }
    { PreContactConfig c; c.hold_s = 0; names(validate(c), "precontact.hold_s"); }
    { PreContactConfig c; c.contact_lost_grace_s = 2; names(validate(c), "precontact.contact_lost_grace_s"); }
    { ControlConfig c; c.precontact.abort_force_n = 1.0; names(validate(c), "precontact.abort_force_n"); }
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(defaults_are_the_papers),
        cmocka_unit_test(conversions_in_one_place),
        cmocka_unit_test(bad_values_are_named),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
