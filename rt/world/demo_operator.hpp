// The scripted operator of the demo and the system tests: a person's hand on the Falcon grip,
// doing what the paper's participants did (§4.1-4.2) for each object of a trial list, in the
// trial's condition (TrialPlan): variable, as Exp. 2 with Eq. (14): select F1-F3, pre-contact
// (close to a light touch, hold about 1 s, release), wait for k_p, squeeze, open the hand again;
// constant, as §4.2.2's constant condition and Exp. 1's presentations: no pre-contact, the
// experimenter sets the mapping (and, for Exp. 1, k_p) by command, the operator closes to a first
// touch, backs off, waits for the k_p ramp to settle and squeezes. It reacts to what a person would perceive (the
// felt force, contact, the pre-contact state shown on the screen) and uses the selection buttons
// as a clutch when the Falcon's workspace runs out. While squeezing it measures the feedback
// stiffness it feels, K_m = dF_m/dz (N/m), by least squares over the loading part of each squeeze.
#pragma once

#include <array>
#include <cstdint>

#include "rt/app/master_control.hpp"  // MasterView: what the operator sees
#include "rt/config/config.hpp"
#include "rt/world/felt_stiffness.hpp"

namespace teleop::world {

using app::MasterView;
using app::kFingers;

// The condition of one trial (paper §4.2.2: each participant ran both mappings).
enum class Condition : std::uint8_t { kVariable, kConstant };
const char* to_string(Condition c) noexcept;

struct TrialPlan {
    Condition condition = Condition::kVariable;
    // Constant condition only: > 0 issues the experimenter's `kp X` (deg/m, Exp. 1's
    // presentations) before the trial; 0 keeps the config's constant k_p (400 deg/m, §3.2).
    double kp_deg_per_m = 0.0;
    // > 0: this trial's squeezes (1..kMaxSqueezes), so a procedure that needs fewer grasps of one
    // presentation than of another (Exp. 1's three per interval, Exp. 2's training five) does not
    // pay for the others; 0 keeps DemoOperatorConfig::squeezes.
    int squeezes = 0;
};

// What the operator does in one tick: where the hand on the grip goes, which buttons it holds,
// and the station's commands this tick (docs/commands.md): a pre-contact, and the experimenter's
// mapping and k_p at the start of a trial (mapping before kp, in that order).
struct OperatorAction {
    std::array<double, 3> reference{};  // m, where the operator's hand wants the grip
    std::uint8_t buttons = 0;
    bool start_precontact = false;
    bool set_mapping = false;
    bool variable_mapping = true;       // with set_mapping: `mapping variable` or `mapping constant`
    double kp_deg_per_m = 0.0;          // > 0: `kp X`
};


// What the hand on the grip feels (the world's ground truth, the emulated mechanism): where the
// grip is and the force the Falcon pushes back on the hand with, along the squeeze (z).
struct GripFeel {
    double z = 0.0;  // m, the mechanism's measured z
    double f = 0.0;  // N, the motors' force on the hand against +z (positive resists the squeeze)
};

constexpr int kMaxSqueezes = 8;
constexpr int kMaxTrials = config::kMaxEmulationTrials;

struct DemoOperatorConfig {
    int trials = 4;
    int squeezes = 3;             // per trial, 1..kMaxSqueezes
    std::array<std::uint8_t, 4> button_of{0x08, 0x04, 0x02, 0x01};
    double z_back = 0.090, z_front = 0.165, z_rest = 0.110;  // m, the usable workspace along z
    double v_approach = 0.10, v_press = 0.015, v_release = 0.10, v_squeeze = 0.06;  // m/s
    double press_room = 0.025;    // m of travel kept in front for the pre-contact press
    double squeeze_room = 0.05;   // m of travel a squeeze needs in front (plush doll at 150 deg/m)
    double f_squeeze = 1.8;       // N felt: the squeeze turns back here
    double f_fit_min = 0.2;       // N: K_m is fitted over [f_fit_min, f_squeeze]
    double felt_d = 0.010;        // m past the first felt touch: the terminal-force cue
    double open_angle = 0.35;     // rad: the hand is open again (objects touch from 0.45 rad)
    double swap_angle = 0.20;     // rad: a trial ends with the hand this open, so the experimenter can swap (SlaveWorld)
    double kp_settle_s = 0.6;     // wait after k_p is decided (the ramp is 0.5 s); constant: k_p unchanged this long
    double timeout_s = 40.0;      // per trial: give up, record it as failed
    double tick_s = 1e-3;         // s between two tick() calls: the master's loop period (rt.period_us)
    int precontact_attempts = 3;  // an aborted pre-contact is tried again, up to this many in all
    double release_stuck_s = 1.0;  // s still pressing at the back of the workspace before a release clutches forward
    // A squeeze that started in front of z_back and runs out of travel (the grip at z_front before
    // f_squeeze is felt) is not a squeeze: the operator lets go, clutches back and squeezes again
    // from z_back, its time counted in the grasp's, up to this many times per trial (the case is
    // the first squeeze after a pre-contact; a force that never reaches f_squeeze, the caps at a
    // high k_p, would otherwise double every squeeze). One that started at the back is kept as it
    // is (more travel there is not).
    int squeeze_retries = 1;
    // true: the operator is the experimenter too, issuing each trial's mapping (and k_p) by command
    // from its plan. false (emulation.operator = "participant", a rig a station leads): the
    // participant only; it commands no mapping or k_p and runs each trial in the mapping the master
    // runs at the trial's start (the plan's condition is then set from it; a station that sets
    // the mapping and k_p per presentation is the experimenter).
    bool sets_mapping = true;
    std::array<TrialPlan, kMaxTrials> plan{};  // per trial; default all variable
};

struct TrialResult {
    bool done = false, timed_out = false;
    TrialPlan plan;               // the condition it ran in
    control::PreContactState precontact = control::PreContactState::idle;
    control::PreContactAbort abort = control::PreContactAbort::none;
    double ks_paper = 0.0, ks_si = 0.0, ks_confidence = 0.0;
    double k_p = 0.0;             // rad/m after the ramp
    double k_m = 0.0;             // N/m, felt at the grip (ground truth), mean over the fitted squeezes
    double k_m_product = 0.0;     // N/m, the same fit on the product's view (encoder z, commanded F_m)
    double f_at_d = 0.0;          // N, felt force felt_d past the first touch, mean over squeezes that reached it
    int squeezes = 0;             // squeezes done
    int fitted = 0;               // squeezes whose ground-truth fit had enough points (>= 10 with all in contact)
    std::array<SqueezeFeel, kMaxSqueezes> felt{};     // per squeeze, ground truth
    std::array<SqueezeFeel, kMaxSqueezes> product{};  // per squeeze, the product's view
    // per squeeze, s from the decision to squeeze (a clutch back included) to the release (no
    // contact, no force): a grasp's time, for "grasps until a decision x time per grasp"
    std::array<double, kMaxSqueezes> squeeze_s{};
    int attempts = 0;             // pre-contacts tried on this object
    double max_finger_force = 0.0, max_f_m = 0.0;
    double t_start = 0.0, t_end = 0.0;  // s
};

class DemoOperator {
public:
    explicit DemoOperator(const DemoOperatorConfig& cfg) noexcept;

    OperatorAction tick(const MasterView& v, const GripFeel& grip) noexcept;
    bool finished() const noexcept { return phase_ == Phase::kDone; }
    int trials_done() const noexcept { return trial_; }
    const TrialResult& result(int i) const noexcept { return results_[static_cast<std::size_t>(i)]; }
    const char* phase_name() const noexcept;
    // The plan of a trial not yet started (an adaptive procedure, Exp. 1's staircase, sets trial
    // i + 1 after trial i finished; the operator reads it when the trial starts). False otherwise.
    bool set_plan(int trial, const TrialPlan& p) noexcept;
    const TrialPlan& plan(int trial) const noexcept { return cfg_.plan[static_cast<std::size_t>(trial)]; }

private:
    enum class Phase : std::uint8_t {
        kHoming, kWaitReady, kSetup, kSelect, kPrepare, kStartPreContact, kApproach, kPress, kRelease, kWaitKp,
        kSqueezeIn, kSqueezeOut, kOpen, kClutch, kDone
    };
    void enter(Phase p, const MasterView& v) noexcept;
    bool all_selected(const MasterView& v) const noexcept;
    bool none_selected(const MasterView& v) const noexcept;
    bool toggle_fingers(const MasterView& v, bool want_selected) noexcept;  // true when done
    void clutch(Phase resume, double z_to, const MasterView& v) noexcept;
    void move(double velocity, double dt) noexcept;
    void squeeze_from_back(const MasterView& v) noexcept;
    void finish_trial(const MasterView& v, bool timed_out) noexcept;
    void fit_end() noexcept;
    bool constant() const noexcept { return cfg_.plan[static_cast<std::size_t>(trial_)].condition == Condition::kConstant; }
    bool kp_settled(const MasterView& v, double dt) noexcept;
    int squeezes_wanted() const noexcept;
    Phase after_prepare() const noexcept { return constant() ? Phase::kApproach : Phase::kStartPreContact; }

    DemoOperatorConfig cfg_;
    Phase phase_ = Phase::kHoming, resume_ = Phase::kDone;
    double z_, clutch_to_ = 0.0, clear_z_ = 0.0, t_ = 0.0, t_phase_ = 0.0, t_trial_ = 0.0;
    bool started_ = false, clutch_released_ = false, trial_started_ = false;
    std::uint8_t buttons_ = 0;
    int press_ticks_ = 0, finger_ = 0;
    int trial_ = 0, squeeze_ = 0;
    bool squeeze_again_ = false;  // the last squeeze ran out of travel: release and do it again
    int retries_ = 0;             // squeezes done again in this trial
    double squeeze_from_z_ = 0.0;  // m, where this squeeze's travel starts
    double t_squeeze_ = 0.0, kp_seen_ = 0.0, kp_still_s_ = 0.0;
    double stuck_s_ = 0.0;  // kRelease: s pressing with the grip at the back
    SqueezeFit fit_truth_, fit_product_;
    std::array<TrialResult, kMaxTrials> results_{};
};

}  // namespace teleop::world
