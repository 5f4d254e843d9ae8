// One presentation on the full stack: both applications (real control, drivers on the emulated
// Falcon and hand, the in-memory link) in lockstep, the scripted operator grasping one object a
// given number of times under one mapping. What comes back is what the participant model may
// sense: per squeeze, the felt stiffness at the grip (the world's ground truth, issue 11 §1) and
// how long the squeeze took, plus the k_p the product chose (for the record, not for the model).
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace teleop::experiment_tool {

enum class Mapping { variable, constant };
const char* to_string(Mapping m) noexcept;

struct PresentationSpec {
    std::string object;            // an object name of the objects file
    std::string objects_file;      // tools/deploy/objects.toml of the tree
    Mapping mapping = Mapping::constant;
    double kp_deg_per_m = 400.0;   // the constant mapping's k_p (Exp. 1's reference or comparison)
    int squeezes = 3;              // grasps in this presentation (<= rt/world kMaxSqueezes)
    unsigned seed = 1;             // the boxes' sensor noise and the runner's interleaving
    double link_delay_s = 0.0;     // one-way link delay (section 5 sweep)
    double ks_bias = 1.0;          // the estimator's K_s scaled by this (section 5 sweep)
    double alpha = 1.5, c = -200.0;  // Eq. (9) of the variable mapping (section 5 sweep)
    double ks_paper_per_si = 0.0;  // the K_s scale of the run's calibration (world::run_calibration); 0: the product's default
};

struct Squeeze {
    double k_m = 0.0;       // N/m felt at the grip (ground truth fit); 0 if the fit was not valid
    double f_at_d = 0.0;    // N, terminal force at the fixed displacement (NaN -> 0)
    double k_m_product = 0.0;  // N/m, the product's own view, for the record
    double duration_s = 0.0;   // s, this grasp's time (decision to squeeze to release, rt/world)
    bool valid = false;
};

struct PresentationResult {
    bool done = false;
    std::string error;       // the rig did not build or the trial timed out
    double kp_deg_per_m = 0.0;
    double ks_paper = 0.0;   // the pre-contact's estimate (variable mapping), 0 otherwise
    double sim_s = 0.0;      // virtual time the whole run took
    double cpu_s = 0.0;      // and the CPU time it cost
    std::vector<Squeeze> squeezes;
};

// One presentation on a rig of its own (built, homed, run, dropped).
PresentationResult present(const PresentationSpec& spec);

// Many presentations on one rig, one trial each, as a lab runs a session: the boxes start and home
// once; between two trials the experimenter swaps the object in the open hand
// (world::SlaveWorld::swap_object) and sets the next trial's condition, k_p and squeezes (the
// trial plan: the station's commands). What belongs to the rig (the objects file, the seed, α, C,
// the K_s bias, the link delay) is the first spec's; later specs may change only the object, the
// mapping, k_p and the squeezes. A new rig is built when a trial fails or the operator's trial
// list (world::kMaxTrials) is used up.
class SessionRig {
public:
    SessionRig();
    ~SessionRig();
    PresentationResult present(const PresentationSpec& spec);
    int rigs_built() const noexcept { return built_; }

private:
    struct Rig;
    bool start(const PresentationSpec& spec, std::string* error);
    std::unique_ptr<Rig> rig_;
    int next_trial_ = 0, built_ = 0;
};

}  // namespace teleop::experiment_tool
