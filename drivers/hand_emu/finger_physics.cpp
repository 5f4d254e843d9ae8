#include "drivers/hand_emu/finger_physics.hpp"

#include <cmath>

namespace teleop::hand_emu {

FingerPhysics::FingerPhysics(const FingerParams& p, double q0) noexcept : p_(p) {
    // The puck's encoder reads 0 at power-up wherever the finger is; HI re-zeroes it at the stop.
    motor_at_zero_ = -q0 * p_.counts_per_rad;
    s_.q_drive = q0;
    s_.q = q0;
}

double FingerPhysics::solve_link(double q_drive, double q_prev, double dt) const noexcept {
    if (object_ == nullptr || q_drive <= contact_) return q_drive;
    // Quasi-static link: drive spring against the object, k_d·(q_d − q) = τ_obj(q, (q − q_prev)/dt).
    // f(q) = k_d·(q_d − q) − τ_obj falls with q and changes sign on [contact, q_d], so there is
    // one root. Newton's method inside that bracket (a bisection step whenever Newton would leave
    // it) reaches it in a handful of Hunt-Crossley evaluations where plain bisection took 50,
    // each with a pow: the emulated hand's largest cost in lockstep (docs/performance.md).
    const HuntCrossley& o = *object_;
    double lo = contact_, hi = q_drive;
    double q = q_prev > lo && q_prev < hi ? q_prev : 0.5 * (lo + hi);  // last tick's link angle
    for (int i = 0; i < 60; ++i) {
        const double x = q - contact_, xdot = (q - q_prev) / dt;
        const double xn = x > 0.0 ? std::pow(x, o.n) : 0.0;
        const double raw = o.k * xn + o.lambda * xn * xdot;  // contact_torque before its clamp at 0
        const double f = p_.drive_stiffness * (q_drive - q) - (raw > 0.0 ? raw : 0.0);
        if (f > 0.0)
            lo = q;
        else
            hi = q;
        const double dtau = raw > 0.0 && x > 0.0 ? o.n * xn / x * (o.k + o.lambda * xdot) + o.lambda * xn / dt : 0.0;
        double next = q + f / (p_.drive_stiffness + dtau);  // f' = −(k_d + dτ/dq)
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
        const bool done = std::fabs(next - q) <= 1e-14 || hi - lo <= 1e-15;
        q = next;
        if (done) break;
    }
    return q;
}

void FingerPhysics::step(double dt, double motor_torque_units) noexcept {
    // Worm drive: net torque moves the motor; the load only resists, it never back-drives.
    const double load = load_units();
    double w = 0.0;
    if (motor_torque_units > 0.0 && motor_torque_units > load)
        w = p_.speed_per_unit * (motor_torque_units - load);
    else if (motor_torque_units < 0.0)
        w = p_.speed_per_unit * (motor_torque_units - (load > 0.0 ? 0.0 : load));
    double motor = s_.motor + w * dt;

    // TorqueSwitch: past the breakaway torque further closing goes into the clutch.
    double q_drive = (motor - motor_at_zero_ - s_.slip) / p_.counts_per_rad;
    s_.broken_away = p_.breakaway_torque > 0.0 && s_.torque >= p_.breakaway_torque;
    if (s_.broken_away && q_drive > s_.q_drive) {
        s_.slip += (q_drive - s_.q_drive) * p_.counts_per_rad;
        q_drive = s_.q_drive;
    }
    // Joint stops: the stop blocks the worm, so the motor stalls with it.
    s_.at_stop = false;
    if (q_drive < 0.0 || q_drive > p_.q_max) {
        q_drive = q_drive < 0.0 ? 0.0 : p_.q_max;
        motor = q_drive * p_.counts_per_rad + motor_at_zero_ + s_.slip;
        s_.at_stop = true;
    }
    s_.motor_velocity = (motor - s_.motor) / dt;
    s_.motor = motor;
    s_.q_drive = q_drive;
    const double q = solve_link(q_drive, s_.q, dt);
    s_.q_dot = (q - s_.q) / dt;
    s_.q = q;
    s_.torque = p_.drive_stiffness * (q_drive - q);
    if (s_.torque > s_.peak_torque) s_.peak_torque = s_.torque;
    s_.in_contact = object_ != nullptr && q > contact_;
}

}  // namespace teleop::hand_emu
