// Felt stiffness recorded from full-stack presentations, for the large-N runs and the fit of σ:
// per condition (object, mapping, k_p), the runs with their per-squeeze felt K_m. A draw picks one
// run (one placement: under the variable mapping, one pre-contact's K_s and k_p) and then grasps
// from its squeezes with replacement. Perception is sampled on top by the participant model; the
// mechanics are only ever what the rig produced.
#pragma once

#include <map>
#include <random>
#include <string>
#include <vector>

#include "tools/experiment/protocols.hpp"

namespace teleop::experiment {

struct BankRun {
    double kp_deg_per_m = 0, ks_paper = 0;
    std::vector<double> k_m, duration_s;  // per squeeze; k_m <= 0: not a clean fit
};

// k_p is part of the condition only under the constant mapping (Exp. 1's comparison levels).
std::string bank_key(const std::string& object, const std::string& mapping, double kp);

class FeltBank {
public:
    void add(const std::string& key, BankRun run) { runs_[key].push_back(std::move(run)); }
    const std::vector<BankRun>* runs(const std::string& key) const;
    // A presentation drawn from the bank; ok = false when the condition was never recorded.
    Shown draw(const Stimulus& s, std::mt19937_64& rng) const;
    std::vector<double> pooled_km(const std::string& key) const;  // every valid squeeze
    const std::map<std::string, std::vector<BankRun>>& all() const noexcept { return runs_; }

private:
    std::map<std::string, std::vector<BankRun>> runs_;
};

// P(correct) of the 2AFC comparison of `cmp` against `ref` (felt K_m per grasp, pooled) for a
// participant with noise sigma and `grasps` grasps per interval, by Monte Carlo with common
// random numbers (the same draws for every sigma, so the curve in sigma is smooth).
double p_correct_2afc(const std::vector<double>& ref, const std::vector<double>& cmp, double sigma, int grasps,
                      int samples, std::uint64_t seed);

// σ such that the mean over `pairs` of P(correct) equals `target` (the paper: 0.91 at a 70 %
// change). Returns 0 when even σ = 0 stays under the target (the rig's own spread is too large),
// NaN when a pair is empty.
double fit_sigma(const std::vector<std::pair<std::vector<double>, std::vector<double>>>& pairs, double target,
                 int grasps, int samples = 20000, std::uint64_t seed = 91);

}  // namespace teleop::experiment
