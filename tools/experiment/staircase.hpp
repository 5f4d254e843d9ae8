// Exp. 1's adaptive procedure (§4.1.2): a 2AFC 1-up 1-down staircase on Δk_p. The comparison is
// k_p + Δk_p against the reference k_p = 400 °/m; after a correct answer Δk_p goes down one step
// (40 °/m), after a wrong one up one step; the run ends at the third reversal, and K_MRC is the
// mean of the three reversal levels as a relative change Δk_p / k_p.
//
// The paper gives neither the starting Δk_p nor what happens at the bottom; ours: start at
// `start` (default 400 °/m, a 100 % change), never below 0 (at Δk_p = 0 the comparison is still
// the interval scored as correct, so an observer is right half the time and the run turns: a
// floor above 0 lets a good observer sit at it without reversals), never above `max`. A run that reaches `max_trials` without three reversals ends there
// and says so. 1-up 1-down converges where P(correct) = 0.5 (Levitt 1971), which in 2AFC is
// chance: K_MRC measures where the run turned, not a detection level; Fig. 8's 91 % comes from the
// detections counted per Δk_p.
#pragma once

#include <vector>

namespace teleop::experiment {

struct StaircaseConfig {
    double reference_kp = 400.0;  // °/m
    double step = 40.0;           // °/m
    double start = 400.0;         // °/m, the first Δk_p
    double min = 0.0, max = 800.0;
    int reversals = 3;
    int max_trials = 60;
};

class Staircase {
public:
    explicit Staircase(const StaircaseConfig& c = {}) noexcept : c_(c), delta_(c.start) {}
    bool done() const noexcept { return static_cast<int>(reversal_levels_.size()) >= c_.reversals || trials_ >= c_.max_trials; }
    bool converged() const noexcept { return static_cast<int>(reversal_levels_.size()) >= c_.reversals; }
    double delta() const noexcept { return delta_; }            // °/m, the Δk_p of the next trial
    double comparison_kp() const noexcept { return c_.reference_kp + delta_; }
    void record(bool correct) noexcept;
    int trials() const noexcept { return trials_; }
    const std::vector<double>& reversal_levels() const noexcept { return reversal_levels_; }  // °/m
    double kmrc() const noexcept;  // mean reversal Δk_p / reference k_p; NaN before three reversals
    const StaircaseConfig& config() const noexcept { return c_; }

private:
    StaircaseConfig c_;
    double delta_;
    int trials_ = 0;
    int direction_ = 0;  // -1 going down, +1 going up, 0 before the first answer
    std::vector<double> reversal_levels_;
};

}  // namespace teleop::experiment
