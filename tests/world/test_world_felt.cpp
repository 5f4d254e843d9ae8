// The felt-stiffness fit (rt/world/felt_stiffness.hpp): slope, onset, terminal force, rejection.
#include <cmath>

#include "rt/world/felt_stiffness.hpp"
#include "tests/support/cmocka.hpp"

using teleop::world::SqueezeFeel;
using teleop::world::SqueezeFit;

namespace {

// A linear spring of stiffness k touched at z_touch, sampled every 0.1 mm up to z_end.
SqueezeFeel squeeze(SqueezeFit& fit, double k, double z_touch, double z_end, double noise = 0.0) {
    fit.begin();
    int i = 0;
    for (double z = z_touch - 0.005; z <= z_end; z += 1e-4, ++i) {
        const double f = z > z_touch ? k * (z - z_touch) : 0.0;
        fit.add(z, f + (i % 2 ? noise : -noise));
    }
    return fit.end();
}

void slope_of_a_spring(void**) {
    SqueezeFit fit(0.2, 0.010);
    const SqueezeFeel s = squeeze(fit, 150.0, 0.120, 0.135);
    assert_true(s.valid);
    assert_true(std::fabs(s.k_m - 150.0) < 1e-6);
    // onset where the force first reached 0.2 N: 0.2/150 m past the touch, within one sample
    assert_true(std::fabs(s.z_onset - (0.120 + 0.2 / 150.0)) < 1.1e-4);
    // terminal cue: 10 mm past the onset the spring pushes 0.2 + 150 * 0.010 N
    assert_true(std::fabs(s.f_at_d - (0.2 + 1.5)) < 0.02);
}

void alternating_noise_keeps_the_slope(void**) {
    SqueezeFit fit;
    const SqueezeFeel s = squeeze(fit, 40.0, 0.100, 0.150, 0.05);
    assert_true(s.valid);
    assert_true(std::fabs(s.k_m - 40.0) < 0.5);
}

void short_squeeze_has_no_terminal_cue(void**) {
    SqueezeFit fit(0.2, 0.010);
    const SqueezeFeel s = squeeze(fit, 300.0, 0.120, 0.126);  // 5.3 mm of loading
    assert_true(s.valid);
    assert_true(std::isnan(s.f_at_d));
}

void too_few_points_or_no_spread_is_invalid(void**) {
    SqueezeFit fit;
    fit.begin();
    for (int i = 0; i < 5; ++i) fit.add(0.12 + i * 1e-4, 1.0);
    assert_false(fit.end().valid);
    fit.begin();
    for (int i = 0; i < 100; ++i) fit.add(0.12, 1.0 + i * 0.01);  // the grip never moved
    assert_false(fit.end().valid);
    fit.begin();
    for (int i = 0; i < 100; ++i) fit.add(NAN, 1.0);  // a broken sample is never a point
    assert_int_equal(fit.end().points, 0);
}

void begin_forgets_the_last_squeeze(void**) {
    SqueezeFit fit;
    squeeze(fit, 500.0, 0.110, 0.120);
    const SqueezeFeel s = squeeze(fit, 50.0, 0.110, 0.150);
    assert_true(std::fabs(s.k_m - 50.0) < 1e-6);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(slope_of_a_spring),
        cmocka_unit_test(alternating_noise_keeps_the_slope),
        cmocka_unit_test(short_squeeze_has_no_terminal_cue),
        cmocka_unit_test(too_few_points_or_no_spread_is_invalid),
        cmocka_unit_test(begin_forgets_the_last_squeeze),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
