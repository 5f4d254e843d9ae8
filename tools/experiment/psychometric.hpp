// The psychometric function of a 2AFC task, fitted by maximum likelihood (Fig. 8's detections per
// Δk_p): ψ(x) = γ + (1 − γ − λ)·Φ((x − m)/w), γ = 1/2 (guessing in two intervals), λ the lapse
// rate, fixed. Its confidence intervals come from a parametric bootstrap (refits of data drawn
// from the fitted function at the same x and n).
#pragma once

#include <cstdint>
#include <vector>

namespace teleop::experiment {

struct Block {
    double x = 0;  // stimulus level (here the relative change Δk_p / k_p)
    int n = 0;     // trials at x
    int k = 0;     // correct among them
};

struct PsychometricFit {
    double m = 0, w = 1;       // location and width of the cumulative Gaussian
    double gamma = 0.5, lambda = 0.0;
    double log_likelihood = 0;
    bool converged = false;
    int iterations = 0;
    double p(double x) const noexcept;
    double threshold(double p_correct) const noexcept;  // x where ψ(x) = p_correct
};

PsychometricFit fit_psychometric(const std::vector<Block>& data, double lambda = 0.0) noexcept;
double log_likelihood(const std::vector<Block>& data, const PsychometricFit& f) noexcept;

struct BootstrapCi {
    double lo = 0, hi = 0;  // percentile interval
    int samples = 0;        // bootstrap refits that converged
};
// The (1 − level) percentile interval of the threshold at p_correct (e.g. 0.91).
BootstrapCi bootstrap_threshold(const std::vector<Block>& data, const PsychometricFit& fit, double p_correct,
                                int replicates, std::uint64_t seed, double level = 0.95);

}  // namespace teleop::experiment
