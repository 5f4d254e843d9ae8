#include "tools/experiment/stats.hpp"

#include <cmath>

namespace teleop::experiment {

double normal_cdf(double x) noexcept { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

double normal_quantile(double p) noexcept {
    if (!(p > 0 && p < 1)) return p <= 0 ? -INFINITY : INFINITY;
    // bisection on the cdf, then two Newton steps: exact to double precision, fast enough here
    double lo = -40, hi = 40;
    for (int i = 0; i < 200 && hi - lo > 1e-12; ++i) {
        const double m = 0.5 * (lo + hi);
        (normal_cdf(m) < p ? lo : hi) = m;
    }
    double x = 0.5 * (lo + hi);
    for (int i = 0; i < 2; ++i) x -= (normal_cdf(x) - p) / (std::exp(-0.5 * x * x) / std::sqrt(2 * M_PI));
    return x;
}

namespace {
// Continued fraction of the incomplete beta (modified Lentz).
double beta_cf(double a, double b, double x) noexcept {
    constexpr double tiny = 1e-300, eps = 1e-15;
    double c = 1, d = 1 - (a + b) * x / (a + 1);
    d = std::fabs(d) < tiny ? tiny : d;
    d = 1 / d;
    double h = d;
    for (int m = 1; m <= 1000; ++m) {
        const double m2 = 2.0 * m;
        double aa = m * (b - m) * x / ((a + m2 - 1) * (a + m2));
        d = 1 + aa * d; d = std::fabs(d) < tiny ? tiny : d;
        c = 1 + aa / c; c = std::fabs(c) < tiny ? tiny : c;
        d = 1 / d; h *= d * c;
        aa = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1));
        d = 1 + aa * d; d = std::fabs(d) < tiny ? tiny : d;
        c = 1 + aa / c; c = std::fabs(c) < tiny ? tiny : c;
        d = 1 / d;
        const double del = d * c;
        h *= del;
        if (std::fabs(del - 1) < eps) break;
    }
    return h;
}
}  // namespace

double incomplete_beta(double a, double b, double x) noexcept {
    if (x <= 0) return 0;
    if (x >= 1) return 1;
    const double lbt = std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
    const double bt = std::exp(lbt);
    if (x < (a + 1) / (a + b + 2)) return bt * beta_cf(a, b, x) / a;
    return 1 - bt * beta_cf(b, a, 1 - x) / b;
}

double student_t_cdf(double t, double df) noexcept {
    const double tail = 0.5 * incomplete_beta(df / 2, 0.5, df / (df + t * t));
    return t >= 0 ? 1 - tail : tail;
}

double f_cdf(double f, double df1, double df2) noexcept {
    if (f <= 0) return 0;
    return incomplete_beta(df1 / 2, df2 / 2, df1 * f / (df1 * f + df2));
}

double mean(const std::vector<double>& v) noexcept {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? NAN : s / static_cast<double>(v.size());
}

double stddev(const std::vector<double>& v) noexcept {
    if (v.size() < 2) return NAN;
    const double m = mean(v);
    double s = 0;
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / static_cast<double>(v.size() - 1));
}

TTest paired_t(const std::vector<double>& a, const std::vector<double>& b) noexcept {
    TTest r;
    if (a.size() != b.size() || a.size() < 2) return r;
    std::vector<double> d(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) d[i] = a[i] - b[i];
    const double sd = stddev(d);
    if (!(sd > 0)) return r;
    r.df = static_cast<double>(d.size() - 1);
    r.t = mean(d) / (sd / std::sqrt(static_cast<double>(d.size())));
    r.p = 2 * (1 - student_t_cdf(std::fabs(r.t), r.df));
    r.valid = true;
    return r;
}

Anova one_way_anova(const std::vector<std::vector<double>>& groups) noexcept {
    Anova r;
    double n = 0, sum = 0;
    int k = 0;
    for (const auto& g : groups) {
        if (g.empty()) continue;
        ++k;
        n += static_cast<double>(g.size());
        for (double x : g) sum += x;
    }
    if (k < 2 || n <= k) return r;
    const double grand = sum / n;
    double ssb = 0, ssw = 0;
    for (const auto& g : groups) {
        if (g.empty()) continue;
        const double m = mean(g);
        ssb += static_cast<double>(g.size()) * (m - grand) * (m - grand);
        for (double x : g) ssw += (x - m) * (x - m);
    }
    if (!(ssw > 0)) return r;
    r.df_between = k - 1;
    r.df_within = n - k;
    r.f = (ssb / r.df_between) / (ssw / r.df_within);
    r.p = 1 - f_cdf(r.f, r.df_between, r.df_within);
    r.valid = true;
    return r;
}

Interval wilson(int k, int n, double z) noexcept {
    if (n <= 0) return {};
    const double p = static_cast<double>(k) / n, nn = n, z2 = z * z;
    const double c = (p + z2 / (2 * nn)) / (1 + z2 / nn);
    const double h = z * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn)) / (1 + z2 / nn);
    return {c - h, c + h};
}

}  // namespace teleop::experiment
