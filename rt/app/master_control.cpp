#include "rt/app/master_control.hpp"

#include <cmath>

#include "control/decisions.hpp"

namespace teleop::app {

MasterControl::MasterControl(const MasterControlConfig& cfg, link::Endpoint& link, GripRing& grip_in,
                             ForceRing& force_out, MasterViewRing& view_out) noexcept
    : cfg_(cfg),
      link_(link),
      grip_in_(grip_in),
      force_out_(force_out),
      view_out_(view_out),
      mapper_(cfg.control.mapping),
      force_(cfg.control.force, cfg.control.mapping),
      precontact_(cfg.control.precontact, cfg.control.force, cfg.control.mapping),
      kp_(cfg.control.mapping, cfg.control.precontact.tick_rate_hz),
      constant_kp_(cfg.control.mapping.kp_constant()) {
    kp_.request(constant_kp_);
    view_.k_p = kp_.tick(false);
}

void MasterControl::set_variable_mapping(bool variable) noexcept {
    cfg_.variable_mapping = variable;
    if (!variable) set_constant_kp(cfg_.control.mapping.kp_constant());
}

void MasterControl::set_constant_kp(double kp) noexcept {
    constant_kp_ = kp;
    if (!cfg_.variable_mapping) kp_.request(constant_kp_);
}

control::GripInput MasterControl::grip_input() const noexcept {
    control::GripInput g;
    g.x = grip_.position[0];
    g.y = grip_.position[1];
    g.z = grip_.position[2];
    for (std::size_t b = 0; b < 4; ++b) g.buttons[b] = (grip_.buttons & cfg_.button_of[b]) != 0;
    return g;
}

namespace {

link::Mode wire_mode(control::MasterMode m) noexcept {
    switch (m) {
        case control::MasterMode::precontact: return link::Mode::kPreContact;
        case control::MasterMode::grasp: return link::Mode::kGrasp;
        case control::MasterMode::idle: break;
    }
    return link::Mode::kIdle;
}

}  // namespace

void MasterControl::decode(rt::Nanos now, const link::SafetyDecision& d) noexcept {
    view_.t = now;
    if (!latest(grip_in_, grip_)) ++counters_.stale_grip;
    if (link_.fresh()) report_in_ = now;  // the tick the newest report was taken: its lineage's
    view_.homed = grip_.homed != 0;
    view_.grip_valid = grip_.valid != 0;
    view_.grip = grip_.position;
    view_.buttons = 0;
    for (std::size_t b = 0; b < 4; ++b)
        if ((grip_.buttons & cfg_.button_of[b]) != 0) view_.buttons = static_cast<std::uint8_t>(view_.buttons | (1u << b));
    view_.variable_mapping = cfg_.variable_mapping;
    view_.link_up = d.state == link::LinkState::kUp;
    view_.force_scale = d.force_scale;
    if (grip_.fault != 0) device_fault_.store(true, std::memory_order_relaxed);

    const link::SlaveReport& r = link_.report();
    for (int i = 0; i < kFingers; ++i) {
        const auto u = static_cast<std::size_t>(i);
        view_.contact[u] = (r.contact >> i) & 1u;
        view_.finger_force[u] = r.force[u];
    }
    view_.slave_angle = r.angle;
    view_.slave_state = r.state;
    view_.ks_si = r.k_s;
    view_.ks_confidence = control::reported_confidence(r.k_s, r.k_s_rel_std, cfg_.control.estimator);
    view_.ks_paper = cfg_.control.mapping.ks_to_paper(r.k_s);
}

void MasterControl::step(rt::Nanos now) noexcept {
    ++counters_.ticks;
    const link::SafetyDecision& d = link_.poll(now);
    decode(now, d);
    const link::SlaveReport& r = link_.report();
    const control::ReadyDecision rd = control::master_ready(view_.ready, d.resync, view_.link_up, link_.fresh());
    if (rd.reset_mapper) mapper_.reset({r.angle[0], r.angle[1], r.angle[2]}, r.angle[3]);
    view_.ready = rd.ready;

    const control::PreContactOutput pc = precontact(
        control::decode_stiffness(r.k_s, r.k_s_rel_std, r.contact, cfg_.control.mapping));
    view_.k_p = kp_.tick(control::any_contact(view_.contact));  // changes only between grasps, ramped

    const bool tripped = tripped_.load(std::memory_order_relaxed);
    const control::MasterStatus st{view_.ready, view_.homed, view_.grip_valid, tripped};
    if (control::master_active(st)) map_grip(pc.force_cap_n);
    view_.mode = wire_mode(control::master_mode(st, pc));

    const control::FalconForce f = force_.tick(view_.finger_force);  // Eq. (12)
    const double scale = control::force_feedback_scale(view_.homed, tripped, d.peer_current, d.force_scale);
    view_.f_m = f.f_m * scale;
    if (view_.f_m > counters_.max_f_m) counters_.max_f_m = view_.f_m;
    ForceCommand fc;
    fc.force = {f.fx * scale, f.fy * scale, f.fz * scale};
    if (scale > 0.0) {  // a force from the report: it carries the report's lineage
        fc.lineage = r.lineage;
        fc.report_in = report_in_;
    }
    if (!force_out_.try_push(fc)) ++counters_.force_dropped;
    send(now);
}

control::PreContactOutput MasterControl::precontact(const control::ObjectStiffness& reported) noexcept {
    if (precontact_request_.exchange(false, std::memory_order_relaxed)) {
        // a new object: back to the constant mapping (ramped) until its K_s is known
        kp_.request(control::kp_request(cfg_.variable_mapping, cfg_.control.mapping.kp_constant(), constant_kp_));
        precontact_.start();
        ++counters_.precontacts;
    }
    control::PreContactInput in;
    in.selected = mapper_.targets().selected;
    in.in_contact = view_.contact;
    in.finger_force_n = view_.finger_force;
    in.stiffness = reported;
    const control::PreContactOutput pc = precontact_.tick(in);
    view_.precontact = pc.state;
    view_.abort = pc.abort;
    if (pc.kp_changed) {
        // Eq. (9)/(14); the constant mapping keeps its k_p (400 deg/m, or a command's) whatever K_s says
        kp_.request(control::kp_request(cfg_.variable_mapping, pc.kp_target, constant_kp_));
        view_.precontact_ks_paper = pc.ks_paper;
        ++counters_.kp_changes;
    }
    return pc;
}

void MasterControl::map_grip(double force_cap_n) noexcept {
    const control::Coordination co = control::coordinate(mapper_.targets().selected, view_.contact);
    const control::FingerTargets& t =
        mapper_.tick(grip_input(), view_.k_p, view_.finger_force, co.may_close, force_cap_n);  // Eq. (11)
    for (int i = 0; i < kFingers; ++i) view_.target[static_cast<std::size_t>(i)] = t.finger[static_cast<std::size_t>(i)];
    view_.target[3] = t.spread;
    view_.selected = t.selected;
}

void MasterControl::send(rt::Nanos now) noexcept {
    link::MasterCommand c;
    c.mode = view_.mode;
    c.command = link::CommandKind::kTargets;
    c.select = finger_bits(view_.selected);
    if (mapper_.targets().spread_selected) c.select |= 0x08;
    c.finger = view_.target;
    c.k_p = view_.k_p;
    // the grip sample the targets were computed from, and this tick (docs/performance.md §1)
    c.lineage = link::command_lineage(grip_.t, now);
    link_.send(now, c);
    publish(now);
    view_out_.try_push(view_);  // nobody reading (the rig without a display): the ring stays full
}

void MasterControl::publish(rt::Nanos now) noexcept {
    if (tm_control_ != nullptr) {
        MasterSample t{};
        TELEOP_TM_FILL(t, TELEOP_MASTER_SAMPLE);
        tm_control_->write_as(t);
    }
    if (tm_link_ != nullptr && counters_.ticks % 100 == 0) tm_link_->write_as(link_sample(now, link_));
}

}  // namespace teleop::app
