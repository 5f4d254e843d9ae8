#include "rt/world/demo_operator.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::world {
namespace {

using control::PreContactState;

constexpr int kPressTicks = 20;  // a button press, and the pause after it (ticks = ms)

// The homing gesture (drivers/falcon_emu: an axis homes when pulled out, then pushed in).
double homing_z(double t, double z_rest, double z_back) noexcept {
    struct P { double t, z; };
    static constexpr P path[] = {{0.0, -1}, {0.1, -1}, {0.5, 0.175}, {0.65, 0.175}, {1.15, 0.082},
                                 {1.3, 0.082}, {1.6, -2}};
    auto z_of = [&](const P& p) { return p.z == -1 ? z_rest : p.z == -2 ? z_back : p.z; };
    for (std::size_t i = 1; i < std::size(path); ++i) {
        if (t <= path[i].t) {
            const double a = (t - path[i - 1].t) / (path[i].t - path[i - 1].t);
            return z_of(path[i - 1]) + a * (z_of(path[i]) - z_of(path[i - 1]));
        }
    }
    return z_back;
}

double mean_angle(const MasterView& v) noexcept {
    return (v.slave_angle[0] + v.slave_angle[1] + v.slave_angle[2]) / 3.0;
}

double max_angle(const MasterView& v) noexcept {
    return std::max({v.slave_angle[0], v.slave_angle[1], v.slave_angle[2]});
}

bool any(const std::array<bool, kFingers>& a) noexcept { return a[0] || a[1] || a[2]; }
bool all(const std::array<bool, kFingers>& a) noexcept { return a[0] && a[1] && a[2]; }

}  // namespace

const char* to_string(Condition c) noexcept { return c == Condition::kConstant ? "constant" : "variable"; }

DemoOperator::DemoOperator(const DemoOperatorConfig& cfg) noexcept
    : cfg_(cfg), z_(cfg.z_rest), fit_truth_(cfg.f_fit_min, cfg.felt_d), fit_product_(cfg.f_fit_min, cfg.felt_d) {
    cfg_.trials = std::clamp(cfg_.trials, 0, kMaxTrials);
    cfg_.squeezes = std::clamp(cfg_.squeezes, 1, kMaxSqueezes);
}

bool DemoOperator::set_plan(int trial, const TrialPlan& p) noexcept {
    // the hand opening after trial i (kOpen, a clutch in it) is still trial i's: trial i + 1
    // starts when the operator leaves kWaitReady
    const bool started = trial < trial_ || (trial == trial_ && trial_started_);
    if (trial < 0 || trial >= kMaxTrials || started) return false;
    cfg_.plan[static_cast<std::size_t>(trial)] = p;
    return true;
}

// The k_p the station shows has not moved for kp_settle_s: the ramp is over (constant condition).
bool DemoOperator::kp_settled(const MasterView& v, double dt) noexcept {
    if (std::fabs(v.k_p - kp_seen_) > 1e-9) {
        kp_seen_ = v.k_p;
        kp_still_s_ = 0.0;
    } else {
        kp_still_s_ += dt;
    }
    const TrialPlan& p = cfg_.plan[static_cast<std::size_t>(trial_)];
    const bool at_target = p.kp_deg_per_m <= 0 || std::fabs(v.k_p / control::kRadPerDeg - p.kp_deg_per_m) < 0.5;
    return at_target && kp_still_s_ >= cfg_.kp_settle_s;
}

int DemoOperator::squeezes_wanted() const noexcept {
    const int n = cfg_.plan[static_cast<std::size_t>(trial_)].squeezes;
    return n > 0 ? std::min(n, kMaxSqueezes) : cfg_.squeezes;
}

const char* DemoOperator::phase_name() const noexcept {
    static constexpr const char* names[] = {"homing", "wait-ready", "setup", "select", "prepare", "start-precontact",
                                            "approach", "press", "release", "wait-kp", "squeeze-in",
                                            "squeeze-out", "open", "clutch", "done"};
    return names[static_cast<std::size_t>(phase_)];
}

void DemoOperator::enter(Phase p, const MasterView&) noexcept {
    phase_ = p;
    t_phase_ = 0.0;
    press_ticks_ = 0;
    finger_ = 0;
}

bool DemoOperator::all_selected(const MasterView& v) const noexcept { return all(v.selected); }
bool DemoOperator::none_selected(const MasterView& v) const noexcept { return !any(v.selected); }

// Presses the button of each finger whose selection differs from `want_selected`, one at a time.
bool DemoOperator::toggle_fingers(const MasterView& v, bool want_selected) noexcept {
    while (finger_ < kFingers && press_ticks_ == 0 && v.selected[static_cast<std::size_t>(finger_)] == want_selected)
        ++finger_;
    if (finger_ >= kFingers) return true;
    const std::uint8_t bit = cfg_.button_of[static_cast<std::size_t>(finger_)];
    ++press_ticks_;
    if (press_ticks_ <= kPressTicks) buttons_ |= bit;
    else buttons_ &= static_cast<std::uint8_t>(~bit);
    if (press_ticks_ >= 2 * kPressTicks) press_ticks_ = 0;  // look again: did it toggle?
    return false;
}

void DemoOperator::clutch(Phase resume, double z_to, const MasterView& v) noexcept {
    resume_ = resume;
    clutch_to_ = z_to;
    clutch_released_ = false;
    enter(Phase::kClutch, v);
}

// A squeeze needs travel in front: with less than squeeze_room left, clutch back first, so the
// soft objects' low k_p still has the travel for the squeeze.
void DemoOperator::squeeze_from_back(const MasterView& v) noexcept {
    const int s = squeeze_;
    t_squeeze_ = t_;
    const bool back = cfg_.z_front - z_ < cfg_.squeeze_room;
    squeeze_from_z_ = back ? cfg_.z_back : z_;
    if (back) clutch(Phase::kSqueezeIn, cfg_.z_back, v);
    else enter(Phase::kSqueezeIn, v);
    squeeze_ = s;
}

void DemoOperator::move(double velocity, double dt) noexcept {
    z_ = std::clamp(z_ + velocity * dt, cfg_.z_back, cfg_.z_front);
}

void DemoOperator::fit_end() noexcept {
    TrialResult& r = results_[static_cast<std::size_t>(trial_)];
    const std::size_t i = static_cast<std::size_t>(r.squeezes);
    if (i < r.felt.size()) {
        r.felt[i] = fit_truth_.end();
        r.product[i] = fit_product_.end();
        if (r.felt[i].valid) ++r.fitted;
    }
    ++r.squeezes;
    fit_truth_.begin();
    fit_product_.begin();
}

void DemoOperator::finish_trial(const MasterView& v, bool timed_out) noexcept {
    TrialResult& r = results_[static_cast<std::size_t>(trial_)];
    r.done = !timed_out;
    r.timed_out = timed_out;
    r.k_p = v.k_p;
    r.plan = cfg_.plan[static_cast<std::size_t>(trial_)];
    double km = 0, kmp = 0, fd = 0;
    int n = 0, np = 0, nd = 0;
    for (int i = 0; i < std::min(r.squeezes, kMaxSqueezes); ++i) {
        const SqueezeFeel& t = r.felt[static_cast<std::size_t>(i)];
        const SqueezeFeel& p = r.product[static_cast<std::size_t>(i)];
        if (t.valid) { km += t.k_m; ++n; }
        if (p.valid) { kmp += p.k_m; ++np; }
        if (std::isfinite(t.f_at_d)) { fd += t.f_at_d; ++nd; }
    }
    r.k_m = n ? km / n : 0.0;
    r.k_m_product = np ? kmp / np : 0.0;
    r.f_at_d = nd ? fd / nd : 0.0;
    r.t_end = t_;
    ++trial_;
    trial_started_ = false;
    squeeze_again_ = false;
    retries_ = 0;
}

OperatorAction DemoOperator::tick(const MasterView& v, const GripFeel& grip) noexcept {
    const double dt = cfg_.tick_s;
    t_ += dt;
    t_phase_ += dt;
    OperatorAction out;
    if (trial_ < cfg_.trials && phase_ != Phase::kHoming && phase_ != Phase::kWaitReady) {
        TrialResult& r = results_[static_cast<std::size_t>(trial_)];
        for (double f : v.finger_force) r.max_finger_force = std::max(r.max_finger_force, f);
        r.max_f_m = std::max(r.max_f_m, v.f_m);
        // only a trial that has begun can run out of time: the hand opening after the last one
        // (kOpen, its clutches) is not the next trial's, whose clock starts in kWaitReady
        if (trial_started_ && t_ - t_trial_ > cfg_.timeout_s) {
            finish_trial(v, true);
            enter(Phase::kOpen, v);
        }
    }

    switch (phase_) {
        case Phase::kHoming:
            z_ = homing_z(t_phase_, cfg_.z_rest, cfg_.z_back);
            if (t_phase_ > 1.7) {
                if (v.homed) enter(Phase::kWaitReady, v);
                else t_phase_ = 0.0;  // not homed: the gesture again
            }
            break;
        case Phase::kWaitReady:
            if (v.ready && v.link_up && t_phase_ > 0.2) {
                if (trial_ >= cfg_.trials) { enter(Phase::kDone, v); break; }
                t_trial_ = t_;
                trial_started_ = true;
                results_[static_cast<std::size_t>(trial_)].t_start = t_;
                results_[static_cast<std::size_t>(trial_)].attempts = constant() ? 0 : 1;
                enter(Phase::kSetup, v);
            }
            break;
        case Phase::kSetup: {  // the experimenter sets the trial's mapping (and k_p) at the station
            TrialPlan& p = cfg_.plan[static_cast<std::size_t>(trial_)];
            if (!cfg_.sets_mapping) p = TrialPlan{v.variable_mapping ? Condition::kVariable : Condition::kConstant, 0.0, p.squeezes};
            else if (t_phase_ <= dt * 1.5) {
                out.set_mapping = true;
                out.variable_mapping = p.condition == Condition::kVariable;
                if (p.condition == Condition::kConstant && p.kp_deg_per_m > 0) out.kp_deg_per_m = p.kp_deg_per_m;
            }
            kp_seen_ = v.k_p;
            kp_still_s_ = 0.0;
            if (t_phase_ > 0.02) enter(Phase::kSelect, v);  // the commands are taken on the next master tick
            break;
        }
        case Phase::kSelect:
            if (toggle_fingers(v, true) && all_selected(v))
                enter(mean_angle(v) < cfg_.open_angle - 0.05 ? Phase::kPrepare : after_prepare(), v);
            break;
        case Phase::kPrepare:  // after the hand's start-up (HI opens to 0): close to the open pose
            move(cfg_.v_approach, dt);
            if (mean_angle(v) >= cfg_.open_angle - 0.02) {
                // start the pre-contact from the back of the workspace: room to approach and press
                if (z_ > cfg_.z_back + 0.02) clutch(after_prepare(), cfg_.z_back, v);
                else enter(after_prepare(), v);
            } else if (z_ >= cfg_.z_front) {
                clutch(Phase::kPrepare, cfg_.z_back, v);
            }
            break;
        case Phase::kStartPreContact:
            out.start_precontact = t_phase_ <= dt * 1.5;
            if (v.precontact == PreContactState::approach) {
                enter(Phase::kApproach, v);
            } else if (t_phase_ > 0.5) {
                // still aborted after asking: the new one ended at once (a finger still pressing):
                // let go first, then it counts as an attempt (kWaitKp); otherwise ask again
                enter(v.precontact == PreContactState::aborted && (any(v.contact) || v.f_m > 0.1) ? Phase::kRelease
                                                                                              : Phase::kStartPreContact,
                      v);
            }
            break;
        case Phase::kApproach:  // slows down at the first felt touch, as a person would
            move(v.f_m > 0.15 ? cfg_.v_press : cfg_.v_approach, dt);
            if (constant()) {  // no pre-contact: close until every finger touches, then back off
                if (all(v.contact)) {
                    clear_z_ = z_ - 0.01;
                    enter(Phase::kRelease, v);
                } else if (z_ >= cfg_.z_front - cfg_.press_room && !any(v.contact) && v.f_m < 0.1) {
                    clutch(Phase::kApproach, cfg_.z_back, v);
                }
                break;
            }
            if (v.precontact == PreContactState::contact) enter(Phase::kPress, v);
            else if (v.precontact == PreContactState::aborted) enter(Phase::kRelease, v);
            else if (z_ >= cfg_.z_front - cfg_.press_room && !any(v.contact) && v.f_m < 0.1)
                clutch(Phase::kApproach, cfg_.z_back, v);
            break;
        case Phase::kPress:  // keep pushing gently: the 2 N cap holds the fingers (§2.2)
            move(cfg_.v_press, dt);
            if (v.precontact != PreContactState::contact) enter(Phase::kRelease, v);
            break;
        case Phase::kRelease: {  // lift off until nothing is felt, 1 cm more to be clear, then keep still
            // still pressing after a second at the back of the workspace (a clutch in the approach
            // left the grip there, an aborted pre-contact the fingers closed): let go of the
            // fingers, bring the grip forward, and go on opening. Not at once: a touch that is
            // only settling clears by itself, and a clutch would open the hand past where the
            // squeezes reach the object
            stuck_s_ = (any(v.contact) || v.f_m > 0.1) && z_ <= cfg_.z_back ? stuck_s_ + dt : 0.0;
            if (stuck_s_ > cfg_.release_stuck_s) {
                stuck_s_ = 0.0;
                clutch(Phase::kRelease, cfg_.z_front, v);
            } else if (any(v.contact) || v.f_m > 0.1) {
                move(-cfg_.v_release, dt);
                clear_z_ = z_ - 0.01;
            } else if (z_ > clear_z_ && z_ > cfg_.z_back) {  // (at the back already: clear enough)
                move(-cfg_.v_release, dt);
            } else if (constant()) {
                enter(Phase::kWaitKp, v);
                break;
            }
            // an aborted pre-contact is tried again only once nothing touches: a new one started
            // against a pressing finger aborts at once, for ever
            const bool lifted = !any(v.contact) && v.f_m <= 0.1;
            if (!constant() && (v.precontact == PreContactState::kp_set ||
                                (v.precontact == PreContactState::aborted && lifted) ||
                                v.precontact == PreContactState::estimate_ready)) {
                TrialResult& r = results_[static_cast<std::size_t>(trial_)];
                enter(Phase::kWaitKp, v);
                r.precontact = v.precontact;
            }
            break;
        }
        case Phase::kWaitKp: {
            TrialResult& r = results_[static_cast<std::size_t>(trial_)];
            if (constant()) {  // squeeze at the k_p the master holds, once its ramp has settled
                if (kp_settled(v, dt) && !any(v.contact)) {
                    squeeze_ = 0;
                    squeeze_from_back(v);
                }
                break;
            }
            if (v.precontact == PreContactState::kp_set || v.precontact == PreContactState::aborted) {
                r.precontact = v.precontact;
                r.abort = v.abort;
                r.ks_paper = v.precontact_ks_paper;
                r.ks_si = v.ks_si;
                r.ks_confidence = v.ks_confidence;
            }
            if (v.precontact == PreContactState::aborted && r.attempts < cfg_.precontact_attempts) {
                // a person tries the light touch again on the same object (the hand stays closed
                // around it, so the experimenter does not swap it)
                ++r.attempts;
                enter(Phase::kStartPreContact, v);
            } else if (t_phase_ > cfg_.kp_settle_s && v.precontact != PreContactState::estimate_ready) {
                squeeze_ = 0;
                squeeze_from_back(v);
            }
            break;
        }
        case Phase::kSqueezeIn: {
            // slows down as the felt force builds, as a hand does on a hard object
            const double slow = 1.0 - v.f_m / cfg_.f_squeeze;
            move(cfg_.v_squeeze * (slow > 0.2 ? slow : 0.2), dt);
            if (all(v.contact)) {
                fit_truth_.add(grip.z, grip.f);
                fit_product_.add(v.grip[2], v.f_m);
            }
            if (v.f_m >= cfg_.f_squeeze || z_ >= cfg_.z_front) {
                // out of travel before the turning force, having started in front of the back
                // (the plush doll at a low k_p, from where a pre-contact left the grip): only the
                // first part of the loading was felt; from the back there is no more travel to gain
                squeeze_again_ = v.f_m < cfg_.f_squeeze && squeeze_from_z_ > cfg_.z_back + 0.005 &&
                                 retries_ < cfg_.squeeze_retries;
                if (squeeze_again_) {
                    ++retries_;
                    fit_truth_.begin();
                    fit_product_.begin();
                } else {
                    fit_end();
                }
                enter(Phase::kSqueezeOut, v);
            }
            break;
        }
        case Phase::kSqueezeOut:
            move(-cfg_.v_squeeze, dt);
            if (!any(v.contact) && v.f_m < 0.05 && squeeze_again_) {
                squeeze_again_ = false;
                const double t0 = t_squeeze_;
                squeeze_from_back(v);
                t_squeeze_ = t0;  // the same grasp
            } else if (!any(v.contact) && v.f_m < 0.05) {
                if (squeeze_ < kMaxSqueezes)
                    results_[static_cast<std::size_t>(trial_)].squeeze_s[static_cast<std::size_t>(squeeze_)] = t_ - t_squeeze_;
                if (++squeeze_ < squeezes_wanted()) {
                    squeeze_from_back(v);
                } else {
                    finish_trial(v, false);
                    enter(Phase::kOpen, v);
                }
            } else if (z_ <= cfg_.z_back) {
                clutch(Phase::kSqueezeOut, cfg_.z_front, v);
            }
            break;
        case Phase::kOpen: {
            move(-cfg_.v_release, dt);
            if (max_angle(v) <= cfg_.swap_angle) {  // every finger clear: the object can be swapped
                enter(Phase::kWaitReady, v);
            } else if (z_ <= cfg_.z_back) {
                clutch(Phase::kOpen, cfg_.z_front, v);
            }
            break;
        }
        case Phase::kClutch:
            // release control of the fingers, move the grip back, take control again
            if (!clutch_released_) {
                if (toggle_fingers(v, false) && none_selected(v)) {
                    clutch_released_ = true;
                    finger_ = 0;
                    press_ticks_ = 0;
                }
            } else if (z_ != clutch_to_) {
                const double step = cfg_.v_release * dt;
                z_ = std::abs(clutch_to_ - z_) <= step ? clutch_to_ : z_ + (clutch_to_ > z_ ? step : -step);
            } else if (toggle_fingers(v, true) && all_selected(v)) {
                const Phase p = resume_;
                const int s = squeeze_;
                enter(p, v);
                squeeze_ = s;
            }
            break;
        case Phase::kDone:
            z_ = std::max(cfg_.z_back, std::min(z_, cfg_.z_rest));
            break;
    }
    out.reference = {0.0, 0.0, z_};
    out.buttons = buttons_;
    return out;
}

}  // namespace teleop::world
