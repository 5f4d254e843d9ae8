#include "rt/app/slave_control.hpp"

#include <cinttypes>
#include <limits>

#include "control/decisions.hpp"
#include "drivers/barrett/convert.hpp"
#include "drivers/barrett/hand.hpp"

namespace teleop::app {

control::FingerGuardConfig hand_guard_config(const SlaveControlConfig& cfg) noexcept {
    const control::ForceConfig& force = cfg.control.force;
    control::FingerGuardConfig g;
    g.tick_s = 1.0 / cfg.control.precontact.tick_rate_hz;  // the control loop's period (app::at_tick_rate)
    for (int d = 0; d < kAxes; ++d) {
        const auto u = static_cast<std::size_t>(d);
        const bool spread = d == barrett::kSpreadDigit;
        g.q_min[u] = 0.0;
        g.q_max[u] = spread ? barrett::kSpreadMax : barrett::kInnerMax;  // what the driver clamps to
        // The pucks' MV (200 counts/ms fingers, 50 spread: Barrett's defaults, shared/docs
        // barretthand-can.md §5): 2.45 rad/s at the inner link, 4.38 rad/s at the spread. The
        // emulated servo saturates at MT = 2200 units x 100 counts/s per unit = 2.70 rad/s (fingers),
        // so MV is the binding limit: a set-point faster than this only winds up servo lag.
        const double mv_counts_per_s = (spread ? 50.0 : 200.0) * 1e3;
        g.max_rate[u] = mv_counts_per_s / (spread ? barrett::kSpreadCountsPerRad : barrett::kInnerCountsPerRad);
    }
    g.precontact_cap_n = force.precontact_cap_n;
    g.grasp_cap_n = force.grasp_cap_n;
    g.finger_clamp_n = force.finger_force_clamp_n;
    // The digit's drive compliance as the emulator models it (the real BH8-280's is UNCONFIRMED,
    // docs/barretthand.md): at F N on the fingertip the worm output is F * lever / k_d ahead.
    g.compliance_rad_per_n = cfg.finger_lever_m / cfg.drive_stiffness_nm_per_rad;
    return g;
}

link::Lineage report_lineage(const SlaveLineage& l, rt::Nanos now) noexcept {
    link::Lineage out;
    if (l.master.grip == 0) return out;
    // a duration on the wire: 0 .. 4.3 s (a larger one is a stall the loop counters show)
    auto span = [](rt::Nanos from, rt::Nanos to) {
        const rt::Nanos d = to - from;
        return static_cast<std::uint32_t>(d < 0 ? 0 : d > 0xFFFFFFFFLL ? 0xFFFFFFFFLL : d);
    };
    out.grip = l.master.grip;
    out.command = l.master.command;
    out.slave_control_ns = span(l.command_in, l.setpoint_out);
    out.can_ns = span(l.setpoint_out, l.strain_in);
    out.slave_report_ns = span(l.strain_in, now);
    return out;
}

SlaveControl::SlaveControl(const SlaveControlConfig& cfg, link::Endpoint& link, HandSampleRing& hand_in,
                           HandSetpointRing& hand_out, EstimatorSampleRing& est_out,
                           StiffnessRing& est_in, SlaveViewRing& view_out) noexcept
    : cfg_(cfg),
      link_(link),
      hand_in_(hand_in),
      hand_out_(hand_out),
      est_out_(est_out),
      est_in_(est_in),
      view_out_(view_out),
      contact_{control::ContactDetector(cfg.control.contact), control::ContactDetector(cfg.control.contact),
               control::ContactDetector(cfg.control.contact)},
      guard_(hand_guard_config(cfg)),
      compliance_rad_per_n_(hand_guard_config(cfg).compliance_rad_per_n),
      feedback_{control::MovingMean(cfg.control.force.feedback_window), control::MovingMean(cfg.control.force.feedback_window),
                control::MovingMean(cfg.control.force.feedback_window)} {}

void SlaveControl::follow(const link::MasterCommand& cmd) noexcept {
    view_.mode = cmd.mode;
    view_.k_p = cmd.k_p;
    std::array<bool, kFingers> selected{};
    for (int i = 0; i < kFingers; ++i) selected[static_cast<std::size_t>(i)] = (cmd.select >> i) & 1u;
    const control::Coordination co = control::coordinate(selected, view_.contact);  // §3.3

    control::GuardCommand g;
    g.precontact = cmd.mode == link::Mode::kPreContact;
    g.target = cmd.finger;
    // The finger's drive compliance: under a fingertip force F the link sits F * c behind the
    // motor the servo positions, so the operator felt the object in series with the drive (the
    // egg lost 26 % of its K_m, docs/felt.md). A finger in contact is set F * c ahead (F the
    // feedback's shorter mean, c the guard's), so the link, what touches the object, is where the
    // master put it. The guard's force cap still bounds the set-point at angle + cap * c.
    for (int i = 0; i < kFingers; ++i) {
        const auto u = static_cast<std::size_t>(i);
        if (view_.contact[u] && feedback_force_[u] > 0.0) g.target[u] += feedback_force_[u] * compliance_rad_per_n_;
    }
    // The puck's position servo follows its set-point with a first-order lag (5 ms in the
    // emulator): lead the set-point by that much of the targets' velocity (smoothed over 5 ms), so
    // the finger is where the master put it now, not 5 ms ago. Each ms of loop delay let the egg's
    // squeeze ring at 8 Hz against the operator's hand (docs/felt.md). The guard bounds the result.
    for (int i = 0; i < kFingers; ++i) {
        const auto u = static_cast<std::size_t>(i);
        const double v = have_prev_target_ ? (cmd.finger[u] - prev_target_[u]) * cfg_.control.precontact.tick_rate_hz : 0.0;
        target_velocity_[u] += 0.2 * (v - target_velocity_[u]);
        prev_target_[u] = cmd.finger[u];
        g.target[u] += cfg_.servo_lead_s * target_velocity_[u];
    }
    have_prev_target_ = true;
    g.k_p = cmd.k_p;
    g.may_close = co.may_close;
    control::GuardReadings r;
    r.angle = sample_.angle;
    r.force = view_.force;
    // A finger whose torque is not a measurement (a frozen gauge, none read yet) has an unknown
    // force: NaN, which the guard counts as at the cap, so it closes no further.
    for (int i = 0; i < kFingers; ++i)
        if (!((sample_.torque_valid >> i) & 1u)) r.force[static_cast<std::size_t>(i)] = std::numeric_limits<double>::quiet_NaN();
    view_.applied = guard_.step(g, r);
    setpoint_.action = HandAction::kFollow;
    setpoint_.target = view_.applied;
    setpoint_.lineage = {cmd.lineage, command_in_, 0, 0};

    switch (control::follow_state(g.precontact, co.all_touching)) {
        case control::FollowState::precontact: view_.state = link::SlaveState::kPreContact; break;
        case control::FollowState::grasping: view_.state = link::SlaveState::kGrasping; break;
        case control::FollowState::following: view_.state = link::SlaveState::kFollowing; break;
    }
}

void SlaveControl::observe(const HandSample& h, bool estimating) noexcept {
    sample_ = h;
    have_sample_ = true;
    EstimatorSample e;
    e.precontact_serial = object_.serial;
    e.estimating = estimating ? 1 : 0;
    for (int i = 0; i < kFingers; ++i) {
        const auto u = static_cast<std::size_t>(i);
        if ((h.torque_valid >> i) & 1u) {
            contact_[u].update(h.torque[u], h.angle[u]);
            feedback_force_[u] = feedback_[u].update(h.torque[u]) / cfg_.finger_lever_m;
        }
        view_.contact[u] = contact_[u].in_contact();
        // filtered torque: one raw strain sample carries ±0.4 N of noise at the fingertip
        view_.force[u] = contact_[u].filtered_torque() / cfg_.finger_lever_m;
        if (view_.force[u] > counters_.max_force) counters_.max_force = view_.force[u];
        if (estimating && view_.force[u] > counters_.max_precontact_force) counters_.max_precontact_force = view_.force[u];
        e.angle[u] = h.angle[u];
        // not a measurement: NaN, which the estimator drops and counts (bad_input), never fits
        e.torque[u] = (h.torque_valid >> i) & 1u ? h.torque[u] : std::numeric_limits<double>::quiet_NaN();
        e.contact_angle[u] = contact_[u].contact_angle();
        if (view_.contact[u]) e.in_contact |= static_cast<std::uint8_t>(1u << i);
    }
    if (!est_out_.try_push(e)) ++counters_.estimator_dropped;
}

void SlaveControl::step(rt::Nanos now) noexcept {
    ++counters_.ticks;
    const link::SafetyDecision& d = link_.poll(now);
    if (link_.fresh()) command_in_ = now;  // the tick the newest command arrived (its lineage's)
    const link::Mode mode = link_.command().mode;
    const bool live = d.follow && mode != link::Mode::kIdle;
    if (object_.update(live, mode == link::Mode::kPreContact)) ++counters_.precontacts;  // estimators restart
    const bool estimating = object_.estimating(live);
    read_hand(estimating);
    view_.command_seq = 0;
    view_.command_epoch = 0;

    switch (control::hand_decision(tripped_.load(std::memory_order_relaxed), sample_.fault != 0, live, have_applied_)) {
        case control::HandDecision::hold_tripped:
            view_.state = link::SlaveState::kFault;
            setpoint_.action = HandAction::kHold;
            break;
        case control::HandDecision::hold_fault:
            device_fault_.store(true, std::memory_order_relaxed);
            view_.state = link::SlaveState::kFault;
            setpoint_.action = HandAction::kHold;
            break;
        case control::HandDecision::follow:
            if (d.resync) {  // new session: start from where we are
                guard_.reset(sample_.angle);
                have_prev_target_ = false;
                target_velocity_ = {};
            }
            follow(link_.command());
            view_.command_seq = link_.peer_seq();  // the endpoint applies only its highest sequence number
            view_.command_epoch = link_.epoch();
            break;
        case control::HandDecision::hold:
            ++counters_.hold_ticks;
            setpoint_.action = HandAction::kHold;
            view_.state = link_.epoch() > 0 ? link::SlaveState::kHolding : link::SlaveState::kIdle;
            break;
    }
    if (setpoint_.action != HandAction::kFollow) setpoint_.lineage = {};  // not the master's set-points
    if (!hand_out_.try_push(setpoint_)) ++counters_.setpoint_dropped;
    send(now, estimating);
}

void SlaveControl::read_hand(bool estimating) noexcept {
    // Every hand tick's sample, in order, exactly once: the contact filter and the estimator's
    // velocity assume the 1 kHz sequence, however this loop's wake-ups jitter against the hand's.
    HandSample h;
    bool got = false;
    while (hand_in_.try_pop(h)) {
        observe(h, estimating);
        got = true;
    }
    if (!got) ++counters_.stale_hand;
    if (have_sample_ && !have_applied_) {
        guard_.reset(sample_.angle);
        view_.applied = guard_.applied();
        have_applied_ = true;
    }
}

void SlaveControl::send(rt::Nanos now, bool estimating) noexcept {
    latest(est_in_, view_.stiffness);
    // The converged flag can drop for an update or two as data arrives (its threshold is a band on
    // the running std); the last converged K_s of this object stands until a newer one.
    if (control::of_object(view_.stiffness.valid != 0, view_.stiffness.precontact_serial, object_.serial))
        reported_ = view_.stiffness;

    link::SlaveReport r;
    r.state = view_.state;
    r.force = feedback_force_;  // Eq. (12)'s F_si: the shorter mean
    r.contact = finger_bits(view_.contact);
    r.angle = sample_.angle;
    const bool current = control::of_object(reported_.valid != 0, reported_.precontact_serial, object_.serial);
    r.k_s = current ? reported_.ks_si : 0.0;
    r.k_s_rel_std = current ? reported_.rel_std : 0.0;
    r.lineage = report_lineage(sample_.lineage, now);
    link_.send(now, r);
    publish(now, estimating);
    view_.precontacts = object_.serial;
    view_.estimating = estimating;
    view_out_.try_push(view_);  // nobody reading: the ring stays full
}

void SlaveControl::publish(rt::Nanos now, bool estimating) noexcept {
    if (tm_control_ != nullptr) {
        const control::GuardCounters& guard = guard_.counters();
        SlaveSample t{};
        TELEOP_TM_FILL(t, TELEOP_SLAVE_SAMPLE);
        tm_control_->write_as(t);
    }
    if (tm_link_ != nullptr && counters_.ticks % 100 == 0) tm_link_->write_as(link_sample(now, link_));
}

void SlaveControl::print_summary(std::FILE* out) const {
    const SlaveControlCounters& c = counters_;
    const control::GuardCounters& g = guard_.counters();
    std::fprintf(out, "hand: max finger force %.2f N (pre-contact %.2f N), pre-contacts %" PRIu64 "\n",
                 c.max_force, c.max_precontact_force, c.precontacts);
    std::fprintf(out, "hand guard: closing held at the cap %" PRIu64 " finger-ticks, by coordination %" PRIu64
                      ", clamped to the joint range %" PRIu64 " axis-ticks, rate limited %" PRIu64
                      " axis-ticks, commands rejected (NaN/inf) %" PRIu64 "\n",
                 g.force_cap, g.coordination, g.range, g.rate, g.rejected);
    // the driver's sensor checks (docs/barretthand.md), as the hand-io loop last handed them over
    const HandSample& h = sample_;
    std::fprintf(out, "hand: sensor faults: strain gauge froze F1 %" PRIu64 " F2 %" PRIu64 " F3 %" PRIu64
                      ", position jumps F1 %" PRIu64 " F2 %" PRIu64 " F3 %" PRIu64 " spread %" PRIu64 "\n",
                 h.strain_stuck[0], h.strain_stuck[1], h.strain_stuck[2], h.position_jumps[0], h.position_jumps[1],
                 h.position_jumps[2], h.position_jumps[3]);
}

}  // namespace teleop::app
