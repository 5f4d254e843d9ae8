#include "tools/experiment/psychometric.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "tools/experiment/stats.hpp"

namespace teleop::experiment {

double PsychometricFit::p(double x) const noexcept { return gamma + (1 - gamma - lambda) * normal_cdf((x - m) / w); }

double PsychometricFit::threshold(double p_correct) const noexcept {
    const double u = (p_correct - gamma) / (1 - gamma - lambda);
    if (!(u > 0 && u < 1)) return NAN;
    return m + w * normal_quantile(u);
}

double log_likelihood(const std::vector<Block>& data, const PsychometricFit& f) noexcept {
    double ll = 0;
    for (const Block& b : data) {
        const double p = std::clamp(f.p(b.x), 1e-12, 1 - 1e-12);
        ll += b.k * std::log(p) + (b.n - b.k) * std::log1p(-p);
    }
    return ll;
}

PsychometricFit fit_psychometric(const std::vector<Block>& data, double lambda) noexcept {
    PsychometricFit f;
    f.lambda = lambda;
    double lo = INFINITY, hi = -INFINITY;
    for (const Block& b : data)
        if (b.n > 0) { lo = std::min(lo, b.x); hi = std::max(hi, b.x); }
    if (!(hi >= lo)) return f;
    const double span = hi > lo ? hi - lo : 1.0;
    // Nelder-Mead over (m, ln w), started in the middle of the tested range
    using P = std::array<double, 2>;
    auto cost = [&](const P& q) {
        PsychometricFit t = f;
        t.m = q[0];
        t.w = std::exp(q[1]);
        return -log_likelihood(data, t);
    };
    std::array<P, 3> s{P{0.5 * (lo + hi), std::log(span / 4)}, P{0.5 * (lo + hi) + span / 4, std::log(span / 4)},
                       P{0.5 * (lo + hi), std::log(span / 2)}};
    std::array<double, 3> c{cost(s[0]), cost(s[1]), cost(s[2])};
    int it = 0;
    for (; it < 2000; ++it) {
        std::array<int, 3> o{0, 1, 2};
        std::sort(o.begin(), o.end(), [&](int a, int b) { return c[static_cast<std::size_t>(a)] < c[static_cast<std::size_t>(b)]; });
        const P best = s[static_cast<std::size_t>(o[0])], mid = s[static_cast<std::size_t>(o[1])], worst = s[static_cast<std::size_t>(o[2])];
        const double cb = c[static_cast<std::size_t>(o[0])], cm = c[static_cast<std::size_t>(o[1])], cw = c[static_cast<std::size_t>(o[2])];
        if (std::fabs(cw - cb) < 1e-10 && std::fabs(worst[0] - best[0]) < 1e-9 * span && std::fabs(worst[1] - best[1]) < 1e-9) {
            f.converged = true;
            break;
        }
        const P cen{0.5 * (best[0] + mid[0]), 0.5 * (best[1] + mid[1])};
        auto along = [&](double a) { return P{cen[0] + a * (worst[0] - cen[0]), cen[1] + a * (worst[1] - cen[1])}; };
        const std::size_t wi = static_cast<std::size_t>(o[2]);
        const P r = along(-1);
        const double cr = cost(r);
        if (cr < cb) {
            const P e = along(-2);
            const double ce = cost(e);
            s[wi] = ce < cr ? e : r;
            c[wi] = std::min(ce, cr);
        } else if (cr < cm) {
            s[wi] = r;
            c[wi] = cr;
        } else {
            const P k = along(cr < cw ? -0.5 : 0.5);
            const double ck = cost(k);
            if (ck < std::min(cr, cw)) {
                s[wi] = k;
                c[wi] = ck;
            } else {  // shrink towards the best
                for (std::size_t i = 0; i < 3; ++i) {
                    if (i == static_cast<std::size_t>(o[0])) continue;
                    s[i] = P{0.5 * (s[i][0] + best[0]), 0.5 * (s[i][1] + best[1])};
                    c[i] = cost(s[i]);
                }
            }
        }
    }
    const std::size_t b = static_cast<std::size_t>(std::min_element(c.begin(), c.end()) - c.begin());
    f.m = s[b][0];
    f.w = std::exp(s[b][1]);
    f.iterations = it;
    f.log_likelihood = -c[b];
    // a width that ran away (all correct or chance everywhere) is not a fit
    if (!(f.w < 1e3 * span && f.w > 1e-6 * span)) f.converged = false;
    return f;
}

BootstrapCi bootstrap_threshold(const std::vector<Block>& data, const PsychometricFit& fit, double p_correct,
                                int replicates, std::uint64_t seed, double level) {
    BootstrapCi ci;
    std::mt19937_64 rng(seed);
    std::vector<double> th;
    std::vector<Block> sim = data;
    for (int r = 0; r < replicates; ++r) {
        for (Block& b : sim) {
            std::binomial_distribution<int> draw(b.n, fit.p(b.x));
            b.k = draw(rng);
        }
        const PsychometricFit g = fit_psychometric(sim, fit.lambda);
        const double t = g.threshold(p_correct);
        if (g.converged && std::isfinite(t)) th.push_back(t);
    }
    ci.samples = static_cast<int>(th.size());
    if (th.empty()) return ci;
    std::sort(th.begin(), th.end());
    auto q = [&](double a) { return th[static_cast<std::size_t>(std::clamp(a * (th.size() - 1), 0.0, th.size() - 1.0))]; };
    ci.lo = q((1 - level) / 2);
    ci.hi = q(1 - (1 - level) / 2);
    return ci;
}

}  // namespace teleop::experiment
