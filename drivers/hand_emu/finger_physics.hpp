// One BH8-280 digit's mechanics, stepped by its puck: the motor behind a non-backdrivable worm
// (the load can slow it but never turn it), the digit's own drive compliance between the worm
// output and the link (so a rigid object measures no stiffer than the finger), joint stops, the
// TorqueSwitch clutch (inner link stops, motor keeps turning once the drive torque exceeds the
// breakaway torque) and a Hunt-Crossley object contact on the inner link.
#pragma once

#include "drivers/hand_emu/objects.hpp"

namespace teleop::hand_emu {

struct FingerParams {
    double counts_per_rad;          // motor counts per inner-link (or spread) radian
    double q_max;                   // joint range [0, q_max]
    double drive_stiffness = 15.0;  // N·m/rad, the digit's own compliance
    double units_per_nm;            // puck torque units per N·m of joint torque (IPNM / ratio)
    double speed_per_unit = 100.0;  // motor counts/s per net puck torque unit (worm + damping)
    double breakaway_torque = 1.5;  // N·m at which the TorqueSwitch slips; <= 0: no clutch
};

struct FingerState {
    double motor = 0.0;    // motor angle [counts], the puck's encoder before its home offset
    double motor_velocity = 0.0;  // counts/s
    double q_drive = 0.0;  // worm-output angle [rad]
    double q = 0.0;        // inner link (or spread) angle [rad] -- ground truth
    double q_dot = 0.0;
    double torque = 0.0;   // joint torque through the drive [N·m] -- ground truth
    double peak_torque = 0.0;  // the largest `torque` of any sub-step since power-up: what a
                               // reader sampling once a loop period would miss between samples
    double slip = 0.0;     // motor counts absorbed by the clutch (drive the outer link)
    bool in_contact = false;
    bool broken_away = false;
    bool at_stop = false;
};

class FingerPhysics {
public:
    FingerPhysics(const FingerParams& p, double q0) noexcept;

    void set_object(const HuntCrossley* o, double contact_angle) noexcept {
        object_ = o;
        contact_ = contact_angle;
    }
    // Advances by dt [s] with the puck's motor torque command [puck units].
    void step(double dt, double motor_torque_units) noexcept;
    const FingerState& state() const noexcept { return s_; }
    const FingerParams& params() const noexcept { return p_; }
    // The link load seen at the motor [puck units].
    double load_units() const noexcept { return s_.torque * p_.units_per_nm; }

private:
    double solve_link(double q_drive, double q_prev, double dt) const noexcept;

    FingerParams p_;
    FingerState s_;
    double motor_at_zero_;  // motor count where q_drive = 0 (power-up encoder offset)
    const HuntCrossley* object_ = nullptr;
    double contact_ = 0.0;
};

}  // namespace teleop::hand_emu
