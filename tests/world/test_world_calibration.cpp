// The K_s scale from a calibration (rt/world/ks_calibration.hpp, issue 11 §2): the median, the
// config text it writes, and one calibration on the emulated rig whose median maps to 400.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "rt/config/config.hpp"
#include "rt/world/ks_calibration.hpp"
#include "tests/support/objects_file.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;

static void median_of_odd_and_even_counts(void**) {
    assert_true(world::median({3.0, 1.0, 2.0}) == 2.0);
    assert_true(world::median({5.6, 2.5, 7.3, 3.2}) == (3.2 + 5.6) / 2);
}

static void writes_the_key_and_keeps_the_rest(void**) {
    world::Calibration c;
    c.ks_paper_per_si = 90.5;
    c.note = "2026-12-15 test";
    const std::string before = "role = \"slave\"\n[control.mapping]\nks_paper_per_si = 95.2\nalpha_deg_per_m = 1.5\n[rt]\npolicy = \"best_effort\"\n";
    const std::string after = world::with_calibration(before, c);
    assert_non_null(strstr(after.c_str(), "ks_paper_per_si = 90.5"));
    assert_null(strstr(after.c_str(), "95.2"));
    assert_non_null(strstr(after.c_str(), "ks_calibration = \"2026-12-15 test\""));
    assert_non_null(strstr(after.c_str(), "alpha_deg_per_m = 1.5\n[rt]\npolicy"));
    // written again: still one of each
    const std::string twice = world::with_calibration(after, c);
    assert_true(twice == after);
    // no [control.mapping] table: added at the end
    const std::string added = world::with_calibration("role = \"slave\"\n", c);
    assert_non_null(strstr(added.c_str(), "[control.mapping]\nks_paper_per_si = 90.5"));
}

// On the emulated objects the calibration's median maps to 400, and the scale is 400 over the
// median of the estimates, not of the truth (which it is near: the estimator's error).
static void calibration_on_the_emulated_set(void**) {
    config::TeleopConfig sc;
    sc.emulation.objects_file = test::objects_file();
    world::Calibration c;
    std::string err;
    const bool ok = world::run_calibration(sc, {"plush-doll", "ocean-ball", "tennis-ball", "toy-egg"}, "2026-12-15", &c, &err);
    if (!ok) std::fprintf(stderr, "%s\n", err.c_str());
    assert_true(ok);
    std::printf("%s\nks_paper_per_si %.4f\n", c.note.c_str(), c.ks_paper_per_si);
    assert_int_equal(c.ks_si.size(), 4);
    assert_true(std::fabs(c.ks_paper_per_si * world::median(c.ks_si) - 400.0) < 1e-9);
    const double truth_median = (test::object("ocean-ball").k + test::object("tennis-ball").k) / 2;
    assert_true(std::fabs(c.median_si / truth_median - 1.0) < 0.10);
    for (std::size_t i = 1; i < c.ks_si.size(); ++i) assert_true(c.ks_si[i] > c.ks_si[i - 1]);  // the order holds
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(median_of_odd_and_even_counts),
        cmocka_unit_test(writes_the_key_and_keeps_the_rest),
        cmocka_unit_test(calibration_on_the_emulated_set),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
