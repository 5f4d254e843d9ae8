// The two experiments' procedures (§4.1.2, §4.2.1-4.2.2) around a participant and a source of
// presentations. The source is the rig (a full-stack presentation per call) or a bank of felt
// K_m recorded from full-stack runs; the procedures do not know which.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "tools/experiment/participant.hpp"
#include "tools/experiment/record.hpp"
#include "tools/experiment/staircase.hpp"

namespace teleop::experiment {

struct Stimulus {
    std::string object;
    std::string mapping;   // constant | variable
    double kp = 400.0;     // °/m under the constant mapping
    int grasps = 3;
};

struct Shown {
    Felt felt;
    double kp_deg_per_m = 0;  // what the product ran
    double ks_paper = 0;
    bool ok = false;          // the presentation ran to its end
};

using Present = std::function<Shown(const Stimulus&)>;

struct RunContext {
    int participant = 0;
    std::string source = "rig";
    std::uint64_t seed = 1;   // the procedure's own draws (interval order, trial order)
};

// Exp. 1 on one object: the staircase to its end; one row per 2AFC trial.
std::vector<TrialRow> run_exp1(Participant& p, const std::string& object, const StaircaseConfig& sc,
                               const Present& present, const RunContext& ctx);

// The Exp. 2 objects in the screen's order (Fig. 9), softest first.
using ObjectSet = std::array<std::string, kObjects>;

struct Exp2Config {
    int training_grasps = 5;        // per training object and round (§4.2.1)
    int max_training_rounds = 10;   // a participant who never passes stops here (recorded)
    int identification_trials = 5;  // four objects, one twice (§4.2.2)
};

// Exp. 2 under one mapping: training until the test trial is passed, then the identification
// trials. Rows: one per training-test trial and per identification trial.
std::vector<TrialRow> run_exp2(Participant& p, const std::string& mapping, const ObjectSet& objects,
                               const Exp2Config& cfg, const Present& present, const RunContext& ctx);

// Four objects, one of them twice, in random order.
std::vector<int> identification_order(int trials, std::mt19937_64& rng);

}  // namespace teleop::experiment
