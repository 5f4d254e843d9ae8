// The two control loops' decisions, out of their wiring (rt/app/master_control, slave_control):
// what mode the master commands, what the slave's K_s report means, when an object is new, which
// k_p to ask for, how much force feedback the link allows, what the slave does with its hand.
// Pure functions of plain values: the loops decode their messages, call these, encode the result.
#pragma once

#include <array>
#include <cstdint>

#include "control/config.hpp"
#include "control/precontact.hpp"
#include "control/stiffness.hpp"

namespace teleop::control {

// ---- master ----

// Whether the master's loop may map the grip to the fingers: the slave's angles are known
// (ready), the Falcon is homed, the grip reading is valid, and no loop missed its deadlines.
struct MasterStatus {
    bool ready = false, homed = false, grip_valid = false, tripped = false;
};
inline bool master_active(const MasterStatus& s) noexcept {
    return s.ready && s.homed && s.grip_valid && !s.tripped;
}

// The mode the master commands (the wire's Mode without release: the master never sends it).
enum class MasterMode : std::uint8_t { idle, precontact, grasp };
// Pre-contact while the machine approaches or estimates; idle whenever the mapping is off.
MasterMode master_mode(const MasterStatus& s, const PreContactOutput& pc) noexcept;

// The mapping's anchor: a new session (resync) waits for the slave's angles; the first fresh
// report of a live link sets them (reset_mapper), a link down clears them.
struct ReadyDecision {
    bool ready = false;
    bool reset_mapper = false;  // anchor the mapping at the report's angles this tick
};
ReadyDecision master_ready(bool ready, bool resync, bool link_up, bool fresh_report) noexcept;

// The slave's K_s report decoded: k_s > 0 only when its Eq. (6) mean has a converged finger
// behind it; N of Eq. (6) is the report's contact count.
ObjectStiffness decode_stiffness(double ks_si, double rel_std, std::uint8_t contact_bits,
                                 const MappingConfig& mapping) noexcept;
// The confidence the station shows for a reported K_s (0 with none), the one law of hc_estimator.
double reported_confidence(double ks_si, double rel_std, const EstimatorConfig& est) noexcept;

// The k_p to request: the variable mapping's (Eq. 9/14, or the constant default before K_s is
// known), or, under the constant mapping (§3.2), its own k_p whatever K_s says.
inline double kp_request(bool variable_mapping, double variable_kp, double constant_kp) noexcept {
    return variable_mapping ? variable_kp : constant_kp;
}

// Force feedback only from a homed Falcon, untripped, with a report of this session at most one
// loss window old (issue 9: never stale); then the link's own scale.
inline double force_feedback_scale(bool homed, bool tripped, bool peer_current, double link_scale) noexcept {
    return homed && !tripped && peer_current ? link_scale : 0.0;
}

// k_p changes only between grasps: any finger touching holds it.
inline bool any_contact(const std::array<bool, kFingers>& contact) noexcept {
    for (bool c : contact)
        if (c) return true;
    return false;
}

// ---- slave ----

// The estimators' object: each entry into pre-contact on a live link is a new object (a new
// serial; the estimators start again). A tick without a live link keeps the last mode.
struct ObjectSerial {
    std::uint32_t serial = 0;
    bool precontact = false;  // the last live mode was pre-contact
    // True when this tick starts a new pre-contact.
    bool update(bool live, bool precontact_mode) noexcept;
    bool estimating(bool live) const noexcept { return live && precontact; }
};

// A K_s estimate belongs to the current object when valid and of its serial.
inline bool of_object(bool valid, std::uint32_t estimate_serial, std::uint32_t serial) noexcept {
    return valid && estimate_serial == serial;
}

// What the slave does with its hand this tick, in priority order.
enum class HandDecision : std::uint8_t {
    hold_tripped,  // a loop missed its deadlines: hold for good
    hold_fault,    // the driver has put the hand in its safe state
    follow,        // a live link and a start position: the guard follows the master
    hold,          // no live link (handshake pending, or lost)
};
HandDecision hand_decision(bool tripped, bool hand_fault, bool live, bool have_start) noexcept;

// What the slave reports while following.
enum class FollowState : std::uint8_t { precontact, grasping, following };
inline FollowState follow_state(bool precontact_mode, bool all_touching) noexcept {
    return precontact_mode ? FollowState::precontact : all_touching ? FollowState::grasping : FollowState::following;
}

}  // namespace teleop::control
