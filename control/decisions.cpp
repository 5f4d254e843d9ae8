#include "control/decisions.hpp"

#include "control/hc_estimator.hpp"

namespace teleop::control {

MasterMode master_mode(const MasterStatus& s, const PreContactOutput& pc) noexcept {
    if (!master_active(s)) return MasterMode::idle;
    const bool precontact_on = pc.state == PreContactState::approach || pc.estimating;
    return precontact_on ? MasterMode::precontact : MasterMode::grasp;
}

ReadyDecision master_ready(bool ready, bool resync, bool link_up, bool fresh_report) noexcept {
    ReadyDecision d;
    d.ready = ready && !resync;
    if (link_up && fresh_report && !d.ready) d.ready = d.reset_mapper = true;
    if (!link_up) d.ready = false;
    return d;
}

ObjectStiffness decode_stiffness(double ks_si, double rel_std, std::uint8_t contact_bits,
                                 const MappingConfig& mapping) noexcept {
    ObjectStiffness s;
    s.valid = ks_si > 0.0;
    if (!s.valid) return s;
    for (int i = 0; i < kFingers; ++i) s.fingers += (contact_bits >> i) & 1;
    s.ks_si = ks_si;
    s.ks_paper = mapping.ks_to_paper(ks_si);
    s.rel_std = rel_std;
    return s;
}

double reported_confidence(double ks_si, double rel_std, const EstimatorConfig& est) noexcept {
    return ks_si > 0.0 ? stiffness_confidence(rel_std, est.converged_rel_std) : 0.0;
}

bool ObjectSerial::update(bool live, bool precontact_mode) noexcept {
    if (!live) return false;
    const bool start = precontact_mode && !precontact;
    precontact = precontact_mode;
    if (start) ++serial;
    return start;
}

HandDecision hand_decision(bool tripped, bool hand_fault, bool live, bool have_start) noexcept {
    if (tripped) return HandDecision::hold_tripped;
    if (hand_fault) return HandDecision::hold_fault;
    if (live && have_start) return HandDecision::follow;
    return HandDecision::hold;
}

}  // namespace teleop::control
