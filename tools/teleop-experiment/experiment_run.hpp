// One `teleop-experiment exp1|exp2|all` run, in three steps:
//  1. record felt banks on the full stack (Exp. 1's k_p levels on its two objects; the four
//     Exp. 2 objects under both mappings; the section 5 variants), seeds in parallel;
//  2. fit the participant model's σ on the Exp. 1 bank only (70 % change detected 91 %);
//  3. the live participants (every presentation a full-stack run of its own) and the large N
//     (perception sampled on top of the banks' per-squeeze felt K_m), then the sweeps.
// Files in the output directory: felt.csv, trials.csv, trials_large.csv, trials_sweep.csv,
// params.txt; the analysis (analyse.hpp) adds summary.txt and the plots.
#pragma once

#include <string>

namespace teleop::experiment_tool {

struct RunOptions {
    std::string command = "all";  // exp1 | exp2 | all | analyse
    int participants = 10;        // live, on the full stack (the paper's ten)
    int large = 200;              // bank-sampled participants
    unsigned seed = 1;
    int jobs = 2;                 // worker processes
    int bank_seeds = 2;           // full-stack runs per bank condition (Exp. 2: three times this)
    bool sweeps = true;
    bool delay_sweep = true;      // the link-delay variants (the product's config, docs/experiments.md)
    double sigma = -1;            // < 0: fit it
    double staircase_start = 400; // °/m, Exp. 1's first Δk_p (the paper gives none; a suite's short run starts lower)
    std::string out, objects_file;
    double ks_paper_per_si = 0;   // set by run_experiments' calibration step (every presentation's K_s scale)
};

bool run_experiments(const RunOptions& o, std::string* error);

}  // namespace teleop::experiment_tool
