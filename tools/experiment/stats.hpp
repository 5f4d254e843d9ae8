// The statistics the paper reports (§4.1.3: a paired t-test; §4.2.3 Table 1: a one-way ANOVA) and
// the distributions behind their p-values, written out so the analysis needs no package.
#pragma once

#include <vector>

namespace teleop::experiment {

double normal_cdf(double x) noexcept;
double normal_quantile(double p) noexcept;     // p in (0, 1)
double incomplete_beta(double a, double b, double x) noexcept;  // regularized I_x(a, b)
double student_t_cdf(double t, double df) noexcept;
double f_cdf(double f, double df1, double df2) noexcept;

double mean(const std::vector<double>& v) noexcept;
double stddev(const std::vector<double>& v) noexcept;  // sample (n - 1)

struct TTest {
    double t = 0, df = 0, p = 1;  // two-sided p
    bool valid = false;           // at least two pairs and a spread in the differences
};
// Paired t-test of a against b (same length): t of the mean of a - b.
TTest paired_t(const std::vector<double>& a, const std::vector<double>& b) noexcept;

struct Anova {
    double f = 0, df_between = 0, df_within = 0, p = 1;
    bool valid = false;  // at least two groups with data and a positive within-group spread
};
Anova one_way_anova(const std::vector<std::vector<double>>& groups) noexcept;

// Wilson score interval of a proportion (k of n) at the normal quantile z.
struct Interval { double lo = 0, hi = 1; };
Interval wilson(int k, int n, double z = 1.959964) noexcept;

}  // namespace teleop::experiment
