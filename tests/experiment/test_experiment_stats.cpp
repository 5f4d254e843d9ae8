// The experiment tool's statistics and psychometric fit against textbook values and against
// Debian's psignifit (run when installed: `make deps`), never against the paper's numbers.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unistd.h>

#include "tools/experiment/psychometric.hpp"
#include "tools/experiment/stats.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop::experiment;

namespace {

bool near(double a, double b, double tol) { return std::fabs(a - b) <= tol; }

// Student (1908) / Cushny & Peebles: extra hours of sleep under two drugs, ten patients. The
// paired t-test gives t = -4.0621, df = 9, p = 0.002833 (R: t.test(..., paired = TRUE)).
void paired_t_sleep_data(void**) {
    const std::vector<double> a{0.7, -1.6, -0.2, -1.2, -0.1, 3.4, 3.7, 0.8, 0.0, 2.0};
    const std::vector<double> b{1.9, 0.8, 1.1, 0.1, -0.1, 4.4, 5.5, 1.6, 4.6, 3.4};
    const TTest t = paired_t(a, b);
    std::printf("paired t = %.4f df = %.0f p = %.6f\n", t.t, t.df, t.p);
    assert_true(t.valid);
    assert_true(near(t.t, -4.0621, 5e-4));
    assert_true(near(t.df, 9, 0));
    assert_true(near(t.p, 0.002833, 5e-6));
    assert_false(paired_t({1.0}, {2.0}).valid);              // one pair: no test
    assert_false(paired_t({1, 2, 3}, {0, 1, 2}).valid);      // no spread in the differences
}

// R's PlantGrowth: one-way ANOVA F(2, 27) = 4.846, p = 0.01591.
void anova_plant_growth(void**) {
    const std::vector<std::vector<double>> g{
        {4.17, 5.58, 5.18, 6.11, 4.50, 4.61, 5.17, 4.53, 5.33, 5.14},
        {4.81, 4.17, 4.41, 3.59, 5.87, 3.83, 6.03, 4.89, 4.32, 4.69},
        {6.31, 5.12, 5.54, 5.50, 5.37, 5.29, 4.92, 6.15, 5.80, 5.26}};
    const Anova a = one_way_anova(g);
    std::printf("F(%.0f, %.0f) = %.4f p = %.5f\n", a.df_between, a.df_within, a.f, a.p);
    assert_true(a.valid);
    assert_true(near(a.f, 4.846, 1e-3));
    assert_true(near(a.df_between, 2, 0) && near(a.df_within, 27, 0));
    assert_true(near(a.p, 0.01591, 1e-5));
    assert_false(one_way_anova({{1.0, 2.0}}).valid);  // one group
}

void distributions(void**) {
    assert_true(near(normal_quantile(0.91), 1.340755, 1e-6));
    assert_true(near(normal_quantile(0.5), 0.0, 1e-12));
    assert_true(near(normal_cdf(1.959964), 0.975, 1e-7));
    assert_true(near(student_t_cdf(2.262157, 9), 0.975, 1e-6));  // t(0.975, 9)
    assert_true(near(f_cdf(3.354131, 2, 27), 0.95, 1e-6));       // F(0.95; 2, 27)
    const Interval w = wilson(9, 10);
    assert_true(w.lo < 0.9 && w.hi > 0.9 && w.hi <= 1.0);
}

// psignifit's own example data set (x, proportion correct, n), 2AFC.
std::vector<Block> psignifit_example() {
    const double rows[][3] = {{1.0, 0.5, 40}, {4.0, 1.0, 40}, {6.0, 1.0, 40}, {1.6, 0.575, 40},
                              {3.5, 0.867, 60}, {1.8, 0.586, 60}, {3.0, 0.817, 60}, {2.5, 0.667, 60}};
    std::vector<Block> d;
    for (const auto& r : rows) d.push_back({r[0], static_cast<int>(r[2]), static_cast<int>(std::lround(r[1] * r[2]))});
    return d;
}

void fit_converges_and_bootstraps(void**) {
    const std::vector<Block> d = psignifit_example();
    const PsychometricFit f = fit_psychometric(d);
    std::printf("fit: m = %.5f w = %.5f ll = %.4f (%d iterations)\n", f.m, f.w, f.log_likelihood, f.iterations);
    assert_true(f.converged);
    // a maximum: every small step away lowers the likelihood
    for (double dm : {-1e-3, 1e-3})
        for (double dw : {-1e-3, 0.0, 1e-3}) {
            PsychometricFit g = f;
            g.m += dm;
            g.w += dw;
            assert_true(log_likelihood(d, g) <= f.log_likelihood + 1e-9);
        }
    const double t91 = f.threshold(0.91);
    assert_true(near(f.p(t91), 0.91, 1e-9));
    const BootstrapCi ci = bootstrap_threshold(d, f, 0.91, 300, 7);
    std::printf("threshold(91%%) = %.4f, 95%% CI [%.4f, %.4f] from %d refits\n", t91, ci.lo, ci.hi, ci.samples);
    assert_true(ci.samples > 290);
    assert_true(ci.lo < t91 && t91 < ci.hi);
    // chance everywhere: whatever the fit, it puts the 91 % point beyond the tested range
    const PsychometricFit flat = fit_psychometric({{1, 40, 20}, {2, 40, 20}, {3, 40, 20}});
    std::printf("chance data: m = %.3g w = %.3g converged %d\n", flat.m, flat.w, flat.converged);
    assert_true(!flat.converged || !(flat.threshold(0.91) < 3.0));
}

// The same data through psignifit (Debian package, legacy engine): cumulative Gaussian, 2AFC,
// lambda fixed at 0; its alpha is our m, its beta our w (F = Phi((x - alpha)/beta)).
void fit_matches_psignifit(void**) {
    if (std::system("command -v psignifit >/dev/null 2>&1") != 0) {
        std::printf("psignifit not installed (make deps): cross-check skipped\n");
        skip();
    }
    char dir[] = "/tmp/teleop-psig-XXXXXX";
    assert_non_null(mkdtemp(dir));
    const std::string data = std::string(dir) + "/dat", prefs = std::string(dir) + "/prefs", out = std::string(dir) + "/out";
    std::FILE* f = std::fopen(data.c_str(), "w");
    for (const Block& b : psignifit_example()) std::fprintf(f, "%.6f %.6f %d\n", b.x, static_cast<double>(b.k) / b.n, b.n);
    std::fclose(f);
    f = std::fopen(prefs.c_str(), "w");
    std::fprintf(f, "#shape cumulative Gaussian\n#n_intervals 2\n#fix_lambda 0\n#runs 0\n#cuts 0.5 0.82\n");
    std::fclose(f);
    const std::string cmd = "psignifit " + data + " " + prefs + " > " + out + " 2>&1";
    assert_int_equal(std::system(cmd.c_str()), 0);
    // the line after "#PA_EST": alpha, beta, gamma, lambda
    std::FILE* in = std::fopen(out.c_str(), "r");
    char line[512];
    double alpha = NAN, beta = NAN;
    bool next = false;
    while (std::fgets(line, sizeof line, in)) {
        if (next) { std::sscanf(line, "%lf, %lf", &alpha, &beta); break; }
        next = std::string(line).rfind("#PA_EST", 0) == 0;
    }
    std::fclose(in);
    std::remove(data.c_str()); std::remove(prefs.c_str()); std::remove(out.c_str()); rmdir(dir);
    const PsychometricFit ours = fit_psychometric(psignifit_example());
    std::printf("psignifit alpha = %.5f beta = %.5f; ours m = %.5f w = %.5f\n", alpha, beta, ours.m, ours.w);
    assert_true(std::isfinite(alpha) && std::isfinite(beta));
    assert_true(near(ours.m, alpha, 2e-3 * std::fabs(alpha)));
    assert_true(near(ours.w, beta, 5e-3 * std::fabs(beta)));
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(paired_t_sleep_data), cmocka_unit_test(anova_plant_growth), cmocka_unit_test(distributions),
        cmocka_unit_test(fit_converges_and_bootstraps), cmocka_unit_test(fit_matches_psignifit)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
