// The experiment a real participant does, one presentation at a time: the procedures of
// tools/experiment (protocols.cpp: run_exp1, run_exp2) unrolled into steps a person can be led
// through. The staircase is Staircase, the identification order
// identification_order, the training pair kTraining, the lengths
// Exp2Config; the random draws are made in run_exp*'s order from the same seed, so the
// same answers give the same trials (tests/station/test_station_procedure.cpp runs the simulated
// participant through both and compares).
//
// Exp. 1: per 2AFC trial two presentations (reference and comparison, in the drawn order), then
// the answer "first" or "second" (the one felt stiffer). Exp. 2, per block of the mapping order:
// five labelled grasps of each training object, a test trial (no picture, answer among the two),
// repeated until passed (at most max_training_rounds), then the identification trials (answer
// among the four, in the screen's order of stiffness).
#pragma once

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "tools/experiment/protocols.hpp"
#include "tools/experiment/session_record.hpp"

namespace teleop::experiment {

struct ProcedureSpec {  // a session's parameters
    std::string experiment;                 // exp1 | exp2
    std::uint64_t seed = 0;
    std::vector<std::string> mapping_order; // exp2: constant / variable, one block each
    std::string object;                     // exp1: the staircase's object ("" the config's)
};

struct ProcedureConfig {
    StaircaseConfig staircase;
    Exp2Config exp2;
    // the screen's order, softest first (Fig. 9); the world's names (tools/deploy/objects*.toml)
    ObjectSet objects{"plush-doll", "ocean-ball", "tennis-ball", "toy-egg"};
    std::string exp1_object = "ocean-ball";
};

// One presentation: what the rig is set to and what the pages show while the participant grasps.
struct Presentation {
    std::string phase;  // staircase | training | training-test | identification
    std::uint32_t block = 1;
    std::string mapping, object;
    double kp_deg_per_m = 400.0;  // commanded under the constant mapping
    int grasps = 3;
    int interval = 0;             // exp1: 1 or 2 (of the trial's two), else 0
    bool labelled = false;        // training: the object's name and picture are shown
    std::vector<std::string> choices;  // the answer buttons; empty: "next" once it was felt
};

class Procedure {
public:
    // *why when the spec is bad.
    static std::optional<Procedure> make(const ProcedureSpec& spec, const ProcedureConfig& cfg, std::string* why);

    bool done() const { return done_; }
    const Presentation& current() const { return queue_.front(); }  // only while !done()
    std::uint64_t step() const { return step_; }                    // counts presentations begun

    // The current presentation was felt and asks no answer: go on. False (*why) otherwise.
    bool next(std::string* why);
    // The answer to the current presentation: the trial's procedure columns into *r (object,
    // phase, block, mapping, k_p columns, comparison_first, answer, correct), then go on.
    bool answer(const std::string& a, TrialRecord* r, std::string* why);
    // Back to where a resumed session stood: its recorded trials' answers, in order.
    bool replay(const std::vector<TrialRecord>& rows, std::string* why);

    const std::string& experiment() const { return experiment_; }
    std::uint64_t seed() const { return seed_; }
    const std::vector<std::string>& mapping_order() const { return mapping_order_; }
    const ProcedureConfig& config() const { return cfg_; }
    const Staircase& staircase() const { return staircase_; }  // exp1
    int training_round() const { return round_; }               // exp2, in the current block

private:
    void begin_exp1_trial();
    void begin_round();
    void begin_identification();
    void begin_block();
    void advance();

    ProcedureConfig cfg_;
    std::string experiment_;
    std::uint64_t seed_ = 0;
    std::vector<std::string> mapping_order_;
    std::size_t block_ = 0;  // index into mapping_order_ (exp2)
    std::mt19937_64 rng_;
    Staircase staircase_;
    int cmp_interval_ = 1;   // exp1
    int round_ = 0;          // exp2 training round in this block
    std::vector<Presentation> queue_;  // front: the current presentation
    std::uint64_t step_ = 0;
    bool done_ = false;
};

// The seed of block b (0-based) of an Exp. 2 session: block 0 runs on the session's own seed.
std::uint64_t block_seed(std::uint64_t seed, std::size_t block);

}  // namespace teleop::experiment
