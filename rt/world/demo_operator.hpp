// The scripted operator of the demo and the system tests: a person's hand on the Falcon grip,
// doing what the paper's participants did in Exp. 2 (§4.2.2) for each object of a trial list:
// select F1-F3, pre-contact (close to a light touch, hold about 1 s, release), wait for k_p, then
// squeeze three times and open the hand again. It reacts to what a person would perceive (the
// felt force, contact, the pre-contact state shown on the screen) and uses the selection buttons
// as a clutch when the Falcon's workspace runs out. While squeezing it measures the feedback
// stiffness it feels, K_m = dF_m/dz (N/m), by least squares over the loading part of each squeeze.
#pragma once

#include <array>
#include <cstdint>

#include "rt/app/master_control.hpp"  // MasterView: what the operator sees

namespace teleop::world {

using app::MasterView;
using app::kFingers;

// What the operator does in one tick: where the hand on the grip goes, which buttons it holds,
// and whether it asks for a pre-contact (the station's command, docs/commands.md).
struct OperatorAction {
    std::array<double, 3> reference{};  // m, where the operator's hand wants the grip
    std::uint8_t buttons = 0;
    bool start_precontact = false;
};


struct DemoOperatorConfig {
    int trials = 4;
    int squeezes = 3;
    std::array<std::uint8_t, 4> button_of{0x08, 0x04, 0x02, 0x01};
    double z_back = 0.090, z_front = 0.165, z_rest = 0.110;  // m, the usable workspace along z
    double v_approach = 0.10, v_press = 0.015, v_release = 0.10, v_squeeze = 0.06;  // m/s
    double press_room = 0.025;    // m of travel kept in front for the pre-contact press
    double squeeze_room = 0.05;   // m of travel a squeeze needs in front (plush doll at 150 deg/m)
    double f_squeeze = 1.8;       // N felt: the squeeze turns back here
    double f_fit_min = 0.2;       // N: K_m is fitted over [f_fit_min, f_squeeze]
    double open_angle = 0.35;     // rad: the hand is open again (objects touch from 0.45 rad)
    double kp_settle_s = 0.6;     // wait after k_p is decided (the ramp is 0.5 s)
    double timeout_s = 40.0;      // per trial: give up, record it as failed
    double tick_s = 1e-3;         // s between two tick() calls: the master's loop period (rt.period_us)
    int precontact_attempts = 3;  // an aborted pre-contact is tried again, up to this many in all
};

struct TrialResult {
    bool done = false, timed_out = false;
    control::PreContactState precontact = control::PreContactState::idle;
    control::PreContactAbort abort = control::PreContactAbort::none;
    double ks_paper = 0.0, ks_si = 0.0, ks_confidence = 0.0;
    double k_p = 0.0;             // rad/m after the ramp
    double k_m = 0.0;             // N/m, felt, mean over the fitted squeezes
    int squeezes = 0;             // squeezes done
    int fitted = 0;               // squeezes whose K_m fit had enough points (>= 10 with all in contact)
    int attempts = 0;             // pre-contacts tried on this object
    double max_finger_force = 0.0, max_f_m = 0.0;
    double t_start = 0.0, t_end = 0.0;  // s
};

class DemoOperator {
public:
    static constexpr int kMaxTrials = 16;
    explicit DemoOperator(const DemoOperatorConfig& cfg) noexcept;

    OperatorAction tick(const MasterView& v) noexcept;
    bool finished() const noexcept { return phase_ == Phase::kDone; }
    int trials_done() const noexcept { return trial_; }
    const TrialResult& result(int i) const noexcept { return results_[static_cast<std::size_t>(i)]; }
    const char* phase_name() const noexcept;

private:
    enum class Phase : std::uint8_t {
        kHoming, kWaitReady, kSelect, kPrepare, kStartPreContact, kApproach, kPress, kRelease, kWaitKp,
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
    void fit_point(double z, double f) noexcept;
    void fit_end() noexcept;

    DemoOperatorConfig cfg_;
    Phase phase_ = Phase::kHoming, resume_ = Phase::kDone;
    double z_, clutch_to_ = 0.0, clear_z_ = 0.0, t_ = 0.0, t_phase_ = 0.0, t_trial_ = 0.0;
    bool started_ = false, clutch_released_ = false;
    std::uint8_t buttons_ = 0;
    int press_ticks_ = 0, finger_ = 0;
    int trial_ = 0, squeeze_ = 0;
    double sz_ = 0, sf_ = 0, szz_ = 0, szf_ = 0, km_sum_ = 0;
    int n_fit_ = 0;
    std::array<TrialResult, kMaxTrials> results_{};
};

}  // namespace teleop::world
