// The slave's control loop (link priority): the master's newest command becomes finger set-points
// through the guard (control/finger_guard.hpp), next to the hand, whatever the master sends: range,
// rate, the force cap (7 N grasping, 2 N in pre-contact, 15 N ceiling; paper §2.2/§3.1, Eq. 12) and
// the coordination (§3.3). Contact by strain-gauge threshold with hysteresis; every sample goes on
// to the estimator loop; K_s and the readings go back to the master. Without a live link
// (handshake pending, or lost) the fingers hold.
#pragma once

#include <array>
#include <atomic>
#include <cstdio>

#include "control/config.hpp"
#include "control/contact.hpp"
#include "control/decisions.hpp"
#include "control/finger_guard.hpp"
#include "control/force_filter.hpp"
#include "ipc/link/endpoint.hpp"
#include "rt/app/estimator_loop.hpp"
#include "rt/app/messages.hpp"
#include "rt/app/telemetry.hpp"
#include "rt/step.hpp"

namespace teleop::app {

struct SlaveControlConfig {
    control::ControlConfig control;
    double finger_lever_m = control::kFingerLeverM;  // joint torque -> fingertip force F_si = tau / lever
    // The digit's drive compliance (hand_shape.hpp): the real BH8-280's is UNCONFIRMED
    // (docs/barretthand.md); the emulated hand models the same value.
    double drive_stiffness_nm_per_rad = control::kDriveStiffnessNmPerRad;
    // The pucks' position servo's time constant, s: the emulated one's (1/kServoRate at the default
    // KP, drivers/hand_emu/puck_emu.cpp); the real puck's is UNCONFIRMED. Set-points lead by this.
    double servo_lead_s = 0.005;
};

// The guard for the BH8-280: its joint ranges, its pucks' velocity limits, its drive's compliance,
// the caps of cfg.control.force.
control::FingerGuardConfig hand_guard_config(const SlaveControlConfig& cfg) noexcept;

struct SlaveControlCounters {
    std::uint64_t ticks = 0;
    std::uint64_t stale_hand = 0;      // no new hand sample this tick
    // The guard's interventions (range, rate, force cap, coordination) are in guard().
    std::uint64_t hold_ticks = 0;      // ticks without a live link
    std::uint64_t estimator_dropped = 0;
    std::uint64_t setpoint_dropped = 0;
    std::uint64_t precontacts = 0;     // pre-contacts started (each resets the estimators)
    double max_force = 0.0;            // N, the largest filtered F_si seen (grasp cap check)
    double max_precontact_force = 0.0; // N, the same while the master's mode was pre-contact
};

// What the loop shows the telemetry, and publishes every tick (SlaveViewRing) for whoever
// watches the slave (the emulated world's experimenter).
struct SlaveView {
    link::SlaveState state = link::SlaveState::kIdle;
    link::Mode mode = link::Mode::kIdle;
    std::array<double, kFingers> force{};
    std::array<bool, kFingers> contact{};
    std::array<double, kAxes> applied{};
    StiffnessReport stiffness{};
    double k_p = 0.0;
    std::uint32_t precontacts = 0;  // pre-contacts started so far (each a new estimate)
    bool estimating = false;        // the master's mode is pre-contact and the link is live
    // The command applied this tick, as the link numbered it: its sequence number within its
    // session and the session's epoch (both 0 on a tick that applied none: holding, idle, fault).
    // What lets a reader check, from telemetry alone, that no older command was applied after a
    // newer one (the set-points cannot show it: the guard and the servo lead change them).
    std::uint64_t command_seq = 0, command_epoch = 0;
};

using SlaveViewRing = ipc::SpscRing<SlaveView, 4>;

// The report's lineage: the master's stamps of the strain reading and the slave's three stages
// (command -> set-points -> strain -> report at `now`), as durations in the slave's clock.
link::Lineage report_lineage(const SlaveLineage& l, rt::Nanos now) noexcept;

class SlaveControl final : public rt::Step {
public:
    SlaveControl(const SlaveControlConfig& cfg, link::Endpoint& link, HandSampleRing& hand_in,
                 HandSetpointRing& hand_out, EstimatorSampleRing& est_out, StiffnessRing& est_in,
                 SlaveViewRing& view_out) noexcept;

    void step(rt::Nanos now) noexcept override;
    // Start-up: where the loop publishes (either may be null).
    void attach_telemetry(ipc::ChannelWriter* control, ipc::ChannelWriter* link) noexcept {
        tm_control_ = control;
        tm_link_ = link;
    }
    // From any thread (the rate supervisor): hold the fingers from the next tick on, for good.
    void trip() noexcept { tripped_.store(true, std::memory_order_relaxed); }
    bool device_fault() const noexcept { return device_fault_.load(std::memory_order_relaxed); }
    const SlaveView& view() const noexcept { return view_; }
    const SlaveControlCounters& counters() const noexcept { return counters_; }
    const control::GuardCounters& guard() const noexcept { return guard_.counters(); }
    // The exit summary's hand lines (forces, pre-contacts, every guard intervention by kind).
    void print_summary(std::FILE* out) const;
    const HandSample& hand() const noexcept { return sample_; }

private:
    void follow(const link::MasterCommand& cmd) noexcept;
    void observe(const HandSample& h, bool estimating) noexcept;
    void read_hand(bool estimating) noexcept;            // every new hand sample, once
    void send(rt::Nanos now, bool estimating) noexcept;  // K_s latch, the report, telemetry, the view
    void publish(rt::Nanos now, bool estimating) noexcept;

    SlaveControlConfig cfg_;
    link::Endpoint& link_;
    HandSampleRing& hand_in_;
    HandSetpointRing& hand_out_;
    EstimatorSampleRing& est_out_;
    StiffnessRing& est_in_;
    SlaveViewRing& view_out_;
    std::array<control::ContactDetector, kFingers> contact_;
    control::FingerGuard guard_;
    double compliance_rad_per_n_;  // the drive's, lever / k_d: set-points lead the link by F * this
    // the forces reported to the master for Eq. (12): a shorter mean than contact's (control/force_filter.hpp)
    std::array<control::MovingMean, kFingers> feedback_;
    std::array<double, kFingers> feedback_force_{};  // N
    std::array<double, kFingers> prev_target_{}, target_velocity_{};  // rad, rad/s: the servo lead
    bool have_prev_target_ = false;
    HandSample sample_{};
    bool have_sample_ = false;
    bool have_applied_ = false;
    control::ObjectSerial object_;  // pre-contacts: the estimators' object
    HandSetpoint setpoint_{};
    rt::Nanos command_in_ = 0;  // the tick the newest command arrived (the lineage's command_in)
    StiffnessReport reported_{};  // the K_s sent to the master: this object's last converged one
    SlaveView view_{};
    SlaveControlCounters counters_;
    ipc::ChannelWriter* tm_control_ = nullptr;
    ipc::ChannelWriter* tm_link_ = nullptr;
    std::atomic<bool> tripped_{false};
    std::atomic<bool> device_fault_{false};
};

}  // namespace teleop::app
