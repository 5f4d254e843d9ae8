#include "tools/experiment/participant.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::experiment {

double Participant::grasp(double k_m) { return std::log(k_m) + c_.sigma * unit_(rng_); }

double Participant::mean_percept(const Felt& f, int grasps, int* used, double* time) {
    double s = 0;
    int n = 0, g = 0;
    double t = 0;
    for (std::size_t i = 0; i < f.k_m.size() && g < grasps; ++i, ++g) {
        t += i < f.duration_s.size() ? f.duration_s[i] : 0.0;
        if (f.k_m[i] > 0) { s += grasp(f.k_m[i]); ++n; }
    }
    *used = g;
    *time = t;
    return n ? s / n : NAN;
}

Decision Participant::choose_stiffer(const Felt& first, const Felt& second) {
    int g1 = 0, g2 = 0;
    double t1 = 0, t2 = 0;
    const double a = mean_percept(first, c_.grasps_2afc, &g1, &t1);
    const double b = mean_percept(second, c_.grasps_2afc, &g2, &t2);
    Decision d;
    d.grasps = g1 + g2;
    d.time_s = t1 + t2;
    if (std::isnan(a) || std::isnan(b)) {
        d.answer = std::uniform_int_distribution<int>(1, 2)(rng_);  // nothing felt: a guess
    } else {
        d.answer = b > a ? 2 : 1;
    }
    d.percept = b - a;
    return d;
}

void Participant::train(int object, const Felt& felt) {
    for (double k : felt.k_m) {
        if (k <= 0) continue;
        memory_sum_[static_cast<std::size_t>(object)] += grasp(k);
        ++memory_n_[static_cast<std::size_t>(object)];
    }
}

std::array<double, kObjects> Participant::prototypes() const noexcept {
    std::array<double, kObjects> p{};
    for (int o : kTraining) {
        const std::size_t i = static_cast<std::size_t>(o);
        p[i] = memory_n_[i] ? memory_sum_[i] / memory_n_[i] : NAN;
    }
    const double gap = std::log(c_.untrained_ratio);
    p[0] = p[1] - gap;
    p[3] = p[2] + gap;
    return p;
}

Decision Participant::identify(const Felt& felt, const std::vector<int>& candidates) {
    std::array<double, kObjects> proto = prototypes();
    if (c_.memory_sigma > 0)
        for (double& x : proto) x += c_.memory_sigma * unit_(rng_);
    Decision d;
    double sum = 0, t = 0;
    int n = 0;
    const int limit = std::min<int>(c_.max_grasps, static_cast<int>(felt.k_m.size()));
    for (int g = 0; g < limit; ++g) {
        const std::size_t i = static_cast<std::size_t>(g);
        t += i < felt.duration_s.size() ? felt.duration_s[i] : 0.0;
        d.grasps = g + 1;
        if (felt.k_m[i] <= 0) continue;
        sum += grasp(felt.k_m[i]);
        ++n;
        const double m = sum / n;
        // floored: a noiseless model (a test's) decides at once instead of dividing by zero
        const double se2 = std::max(1e-12, c_.sigma * c_.sigma / n + c_.memory_sigma * c_.memory_sigma);
        // posterior over the candidates, in log space (far percepts must still name the nearest)
        double best = -INFINITY;
        int arg = -1;
        for (int o : candidates) {
            const double z = m - proto[static_cast<std::size_t>(o)];
            const double l = -0.5 * z * z / se2;
            if (l > best) { best = l; arg = o; }
        }
        double total = 0;
        for (int o : candidates) {
            const double z = m - proto[static_cast<std::size_t>(o)];
            total += std::exp(-0.5 * z * z / se2 - best);
        }
        d.answer = arg;
        d.percept = m;
        if (1.0 / total >= c_.decide_at) break;
    }
    d.time_s = t;
    if (d.answer < 0) d.answer = candidates[std::uniform_int_distribution<std::size_t>(0, candidates.size() - 1)(rng_)];
    return d;
}

}  // namespace teleop::experiment
