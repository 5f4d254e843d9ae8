// The master's control loop (link priority), the paper's Fig. 4 master side: grip position and
// buttons -> motion mapping with the current k_p (Eq. 11) -> finger targets to the slave; the
// slave's finger forces -> force feedback (Eq. 12) -> Falcon force, scaled to zero when the link is
// down. K_s arrives from the slave and sets k_p here (Eq. 9/14) through the pre-contact machine,
// ramped between grasps. Each tick the loop publishes its view (what the station shows the
// operator); who reads it, a display or the emulated world's scripted operator, it never knows.
#pragma once

#include <array>
#include <atomic>

#include "control/config.hpp"
#include "control/contact.hpp"
#include "control/force_map.hpp"
#include "control/kp.hpp"
#include "control/motion_map.hpp"
#include "control/precontact.hpp"
#include "ipc/link/endpoint.hpp"
#include "rt/app/messages.hpp"
#include "rt/app/telemetry.hpp"
#include "rt/step.hpp"

namespace teleop::app {

struct MasterControlConfig {
    control::ControlConfig control;
    bool variable_mapping = true;  // false: the constant mapping of §3.2, K_s is ignored
    // Falcon button bits that toggle F1, F2, F3, spread (docs/mapping.md)
    std::array<std::uint8_t, 4> button_of{0x08, 0x04, 0x02, 0x01};
};

// Everything the loop knows, for telemetry and the station: published every tick (MasterViewRing).
struct MasterView {
    rt::Nanos t = 0;
    bool homed = false, grip_valid = false, link_up = false, ready = false;
    std::array<double, 3> grip{};
    std::array<bool, kFingers> selected{};
    std::array<bool, kFingers> contact{};
    std::array<double, kFingers> finger_force{};
    std::array<double, kAxes> target{};
    std::array<double, kAxes> slave_angle{};
    double f_m = 0.0;          // N, after the link's force scale
    double force_scale = 0.0;
    double k_p = 0.0;          // rad/m in use
    double ks_si = 0.0, ks_paper = 0.0, ks_confidence = 0.0;
    control::PreContactState precontact = control::PreContactState::idle;
    control::PreContactAbort abort = control::PreContactAbort::none;
    std::uint8_t buttons = 0;          // grip buttons held, bit b = button b + 1 (button_of's order)
    bool variable_mapping = true;      // the mapping this tick ran (the command channel sets it)
    double precontact_ks_paper = 0.0;  // the K_s that set k_p (kp_set)
    link::Mode mode = link::Mode::kIdle;
    link::SlaveState slave_state = link::SlaveState::kIdle;
};

// The published view: the control loop writes one per tick, one reader takes the newest.
using MasterViewRing = ipc::SpscRing<MasterView, 4>;

struct MasterControlCounters {
    std::uint64_t ticks = 0, stale_grip = 0, force_dropped = 0;
    std::uint64_t precontacts = 0, kp_changes = 0;
    double max_f_m = 0.0;  // N, the largest force feedback commanded
};

class MasterControl final : public rt::Step {
public:
    MasterControl(const MasterControlConfig& cfg, link::Endpoint& link, GripRing& grip_in, ForceRing& force_out,
                  MasterViewRing& view_out) noexcept;

    void step(rt::Nanos now) noexcept override;
    // From any thread (a signal handler, a tool): start a pre-contact on the next tick.
    void request_precontact() noexcept { precontact_request_.store(true, std::memory_order_relaxed); }
    // From the loop's own thread (the command channel, before a tick). Constant: k_p goes back to
    // the config's constant; variable: k_p stays until the next pre-contact's K_s sets it.
    void set_variable_mapping(bool variable) noexcept;
    // The constant mapping's k_p [rad/m] (Exp. 1's chosen values), ramped between grasps.
    void set_constant_kp(double kp) noexcept;
    bool variable_mapping() const noexcept { return cfg_.variable_mapping; }
    double kp_target() const noexcept { return kp_.target(); }
    void attach_telemetry(ipc::ChannelWriter* control, ipc::ChannelWriter* link) noexcept {
        tm_control_ = control;
        tm_link_ = link;
    }
    // From any thread (the rate supervisor): zero force and hold the slave from the next tick on.
    void trip() noexcept { tripped_.store(true, std::memory_order_relaxed); }
    // For teleopd's main thread, while the loops run.
    bool device_fault() const noexcept { return device_fault_.load(std::memory_order_relaxed); }

    const MasterView& view() const noexcept { return view_; }
    const MasterControlCounters& counters() const noexcept { return counters_; }

private:
    void decode(rt::Nanos now, const link::SafetyDecision& d) noexcept;  // grip and report -> view_
    control::PreContactOutput precontact(const control::ObjectStiffness& reported) noexcept;
    void map_grip(double force_cap_n) noexcept;  // Eq. (11): grip -> finger targets
    void send(rt::Nanos now) noexcept;          // the command, telemetry, the view
    control::GripInput grip_input() const noexcept;
    void publish(rt::Nanos now) noexcept;

    MasterControlConfig cfg_;
    link::Endpoint& link_;
    GripRing& grip_in_;
    ForceRing& force_out_;
    MasterViewRing& view_out_;
    control::MotionMapper mapper_;
    control::ForceMapper force_;
    control::PreContact precontact_;
    control::KpScheduler kp_;
    double constant_kp_;  // rad/m: what the constant mapping uses (config, or a command)
    GripSample grip_{};
    rt::Nanos report_in_ = 0;  // the tick the newest report arrived (the lineage's report_in)
    std::atomic<bool> precontact_request_{false};
    MasterView view_{};
    MasterControlCounters counters_;
    ipc::ChannelWriter* tm_control_ = nullptr;
    ipc::ChannelWriter* tm_link_ = nullptr;
    std::atomic<bool> tripped_{false};
    std::atomic<bool> device_fault_{false};
};

}  // namespace teleop::app
