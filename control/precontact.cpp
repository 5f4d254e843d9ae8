#include "control/precontact.hpp"

#include <cmath>

namespace teleop::control {

const char* to_string(PreContactState s) noexcept {
    switch (s) {
        case PreContactState::idle: return "idle";
        case PreContactState::approach: return "approach";
        case PreContactState::contact: return "contact";
        case PreContactState::release: return "release";
        case PreContactState::estimate_ready: return "estimate_ready";
        case PreContactState::kp_set: return "kp_set";
        case PreContactState::aborted: return "aborted";
    }
    return "?";
}

const char* to_string(PreContactAbort a) noexcept {
    switch (a) {
        case PreContactAbort::none: return "none";
        case PreContactAbort::no_contact_timeout: return "no contact within the approach timeout";
        case PreContactAbort::force_over_cap: return "finger force over the pre-contact abort level";
        case PreContactAbort::contact_lost: return "contact lost before the hold time";
        case PreContactAbort::not_converged: return "stiffness estimate not converged";
        case PreContactAbort::release_timeout: return "object not released within the release timeout";
        case PreContactAbort::cancelled: return "cancelled";
    }
    return "?";
}

namespace {
long to_ticks(double s, double rate) { return static_cast<long>(std::lround(s * rate)); }
}  // namespace

PreContact::PreContact(const PreContactConfig& pc, const ForceConfig& force, const MappingConfig& mapping) noexcept
    : law_(mapping), precontact_cap_n_(force.precontact_cap_n), grasp_cap_n_(force.grasp_cap_n),
      abort_force_n_(pc.abort_force_n), approach_ticks_(to_ticks(pc.approach_timeout_s, pc.tick_rate_hz)),
      hold_ticks_(to_ticks(pc.hold_s, pc.tick_rate_hz)),
      release_ticks_(to_ticks(pc.release_timeout_s, pc.tick_rate_hz)),
      grace_ticks_(to_ticks(pc.contact_lost_grace_s, pc.tick_rate_hz)),
      ramp_ticks_(to_ticks(pc.cap_ramp_s, pc.tick_rate_hz)), ramp_from_n_(pc.ramp_from_n), kp_target_(law_.constant()) {}

void PreContact::enter(PreContactState s) noexcept {
    state_ = s;
    ticks_ = 1;  // the tick that entered the state is its first
    lost_ticks_ = 0;
}

void PreContact::fail(PreContactAbort why) noexcept {
    abort_ = why;
    kp_target_ = law_.constant();  // every abort leaves the constant mapping
    ks_paper_ = 0.0;
    decided_ = true;
    enter(PreContactState::aborted);
}

void PreContact::start() noexcept {
    abort_ = PreContactAbort::none;
    ks_paper_ = 0.0;
    kp_target_ = law_.constant();
    enter(PreContactState::approach);
    ticks_ = 0;  // between ticks: the next tick is the first of the approach
}

void PreContact::cancel() noexcept {
    if (state_ == PreContactState::idle || state_ == PreContactState::aborted ||
        state_ == PreContactState::kp_set)
        return;
    fail(PreContactAbort::cancelled);
}

PreContactOutput PreContact::tick(const PreContactInput& in) noexcept {
    bool touching = false, all_touching = true, any_selected = false, over = false;
    for (int i = 0; i < kFingers; ++i) {
        const auto u = static_cast<std::size_t>(i);
        if (!in.selected[u]) continue;
        any_selected = true;
        touching = touching || in.in_contact[u];
        all_touching = all_touching && in.in_contact[u];
        over = over || !(in.finger_force_n[u] <= abort_force_n_);  // NaN force is over
    }
    ++ticks_;
    switch (state_) {
        case PreContactState::idle:
        case PreContactState::kp_set:
        case PreContactState::aborted:
            break;
        case PreContactState::approach:
            if (over) fail(PreContactAbort::force_over_cap);
            // The hold starts when every selected finger touches: until then coordination (§3.3)
            // keeps the first fingers still, and a still finger teaches the estimator nothing.
            else if (any_selected && all_touching) enter(PreContactState::contact);
            else if (ticks_ >= approach_ticks_) fail(PreContactAbort::no_contact_timeout);
            break;
        case PreContactState::contact:
            lost_ticks_ = touching ? 0 : lost_ticks_ + 1;
            if (over) fail(PreContactAbort::force_over_cap);
            else if (lost_ticks_ > grace_ticks_) fail(PreContactAbort::contact_lost);
            else if (ticks_ >= hold_ticks_) enter(PreContactState::release);
            break;
        case PreContactState::release:
            lost_ticks_ = touching ? 0 : lost_ticks_ + 1;
            if (over) fail(PreContactAbort::force_over_cap);
            else if (lost_ticks_ > grace_ticks_) enter(PreContactState::estimate_ready);
            else if (ticks_ >= release_ticks_) fail(PreContactAbort::release_timeout);
            break;
        case PreContactState::estimate_ready:
            if (!in.stiffness.valid) {
                fail(PreContactAbort::not_converged);
            } else {
                ks_paper_ = in.stiffness.ks_paper;
                kp_target_ = law_.variable(ks_paper_);  // Eq. (9)/(14)
                decided_ = true;
                enter(PreContactState::kp_set);
            }
            break;
    }
    PreContactOutput out;
    out.state = state_;
    out.abort = abort_;
    out.estimating = state_ == PreContactState::contact || state_ == PreContactState::release;
    const bool capped = state_ == PreContactState::approach || out.estimating;
    out.force_cap_n = capped ? precontact_cap_n_ : grasp_cap_n_;
    if (state_ == PreContactState::contact && ramp_ticks_ > 0 && ticks_ < ramp_ticks_) {
        const double from = ramp_from_n_ < precontact_cap_n_ ? ramp_from_n_ : precontact_cap_n_;
        out.force_cap_n = from + (precontact_cap_n_ - from) * static_cast<double>(ticks_) / static_cast<double>(ramp_ticks_);
    }
    out.kp_changed = decided_;
    out.kp_target = kp_target_;
    out.ks_paper = ks_paper_;
    decided_ = false;
    return out;
}

}  // namespace teleop::control
