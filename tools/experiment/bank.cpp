#include "tools/experiment/bank.hpp"

#include <cmath>
#include <cstdio>

namespace teleop::experiment {

std::string bank_key(const std::string& object, const std::string& mapping, double kp) {
    if (mapping != "constant") return object + "|" + mapping;  // k_p is the mapping's own business
    char b[32];
    std::snprintf(b, sizeof b, "%.0f", kp);
    return object + "|" + mapping + "|" + b;
}

const std::vector<BankRun>* FeltBank::runs(const std::string& key) const {
    const auto it = runs_.find(key);
    return it == runs_.end() || it->second.empty() ? nullptr : &it->second;
}

Shown FeltBank::draw(const Stimulus& s, std::mt19937_64& rng) const {
    Shown out;
    const std::vector<BankRun>* rs = runs(bank_key(s.object, s.mapping, s.kp));
    if (!rs) return out;
    const BankRun& r = (*rs)[std::uniform_int_distribution<std::size_t>(0, rs->size() - 1)(rng)];
    if (r.k_m.empty()) return out;
    std::uniform_int_distribution<std::size_t> pick(0, r.k_m.size() - 1);
    for (int g = 0; g < s.grasps; ++g) {
        const std::size_t i = pick(rng);
        out.felt.k_m.push_back(r.k_m[i]);
        out.felt.duration_s.push_back(i < r.duration_s.size() ? r.duration_s[i] : 0.0);
    }
    out.kp_deg_per_m = r.kp_deg_per_m;
    out.ks_paper = r.ks_paper;
    out.ok = true;
    return out;
}

std::vector<double> FeltBank::pooled_km(const std::string& key) const {
    std::vector<double> v;
    if (const auto* rs = runs(key))
        for (const BankRun& r : *rs)
            for (double k : r.k_m)
                if (k > 0) v.push_back(k);
    return v;
}

double p_correct_2afc(const std::vector<double>& ref, const std::vector<double>& cmp, double sigma, int grasps,
                      int samples, std::uint64_t seed) {
    if (ref.empty() || cmp.empty() || grasps < 1 || samples < 1) return NAN;
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> unit(0.0, 1.0);
    std::uniform_int_distribution<std::size_t> pr(0, ref.size() - 1), pc(0, cmp.size() - 1);
    int correct = 0;
    for (int s = 0; s < samples; ++s) {
        double a = 0, b = 0;
        for (int g = 0; g < grasps; ++g) {
            a += std::log(ref[pr(rng)]) + sigma * unit(rng);
            b += std::log(cmp[pc(rng)]) + sigma * unit(rng);
        }
        correct += b > a;
    }
    return static_cast<double>(correct) / samples;
}

double fit_sigma(const std::vector<std::pair<std::vector<double>, std::vector<double>>>& pairs, double target,
                 int grasps, int samples, std::uint64_t seed) {
    auto p = [&](double sigma) {
        double s = 0;
        for (const auto& [ref, cmp] : pairs) s += p_correct_2afc(ref, cmp, sigma, grasps, samples, seed);
        return s / static_cast<double>(pairs.size());
    };
    if (pairs.empty()) return NAN;
    for (const auto& [ref, cmp] : pairs)
        if (ref.empty() || cmp.empty()) return NAN;
    if (p(0.0) <= target) return 0.0;
    double lo = 0.0, hi = 0.5;
    while (p(hi) > target && hi < 20) hi *= 2;
    for (int i = 0; i < 40; ++i) {
        const double m = 0.5 * (lo + hi);
        (p(m) > target ? lo : hi) = m;
    }
    return 0.5 * (lo + hi);
}

}  // namespace teleop::experiment
