#include "drivers/falcon_emu/mechanism.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::falcon_emu {

Mechanism::Mechanism(const falcon::Geometry& g, const MechanismParams& p) noexcept
    : geometry_(g), frames_(g), params_(p) {
    reset(p_);
}

void Mechanism::reset(const Vec3& position) noexcept {
    p_ = position;
    v_.setZero();
    motor_force_.setZero();
    hand_force_.setZero();
    falcon::Legs legs;
    if (falcon::leg_trig(geometry_, frames_, p_, legs)) {
        falcon::jacobian(geometry_, frames_, legs, J_);
        for (int i = 0; i < 3; ++i) theta1_[i] = 2 * std::atan(legs[static_cast<std::size_t>(i)].t1);
    }
}

Vec3 Mechanism::force_for(const std::array<std::int16_t, 3>& motor) const noexcept {
    std::array<std::int16_t, 3> clipped{};
    const int lim = params_.motor_limit;
    for (std::size_t i = 0; i < 3; ++i)
        clipped[i] = static_cast<std::int16_t>(std::clamp<int>(motor[i], -lim, lim));
    return falcon::commands_to_force(J_, clipped, params_.command_scale);
}

void Mechanism::advance(double dt, const std::array<std::int16_t, 3>& motor, const Vec3& hand_ref,
                        const Vec3& hand_ref_velocity, const HandParams& hand) noexcept {
    if (!(dt > 0.0)) return;
    const int n = std::max(1, params_.substeps);
    const double h = dt / n;
    falcon::Legs legs;
    bool moved = false;
    for (int k = 0; k < n; ++k) {
        motor_force_ = force_for(motor);
        hand_force_ = hand.holding
                          ? Vec3(hand.stiffness * (hand_ref - p_) + hand.damping * (hand_ref_velocity - v_))
                          : Vec3::Zero();
        const Vec3 drive = motor_force_ + hand_force_ - params_.viscous * v_;
        // Coulomb friction, semi-implicit: it can stop the grip but never push it backwards.
        const double speed = v_.norm();
        Vec3 v_new;
        if (speed < 1e-9) {
            const double fd = drive.norm();
            v_new = fd <= params_.coulomb ? Vec3::Zero()
                                          : Vec3((h / params_.mass) * (drive - params_.coulomb * drive / fd));
        } else {
            v_new = v_ + (h / params_.mass) * (drive - params_.coulomb * v_ / speed);
            if (v_new.dot(v_) < 0.0 && drive.norm() <= params_.coulomb)  // friction overshot: stuck
                v_new.setZero();
        }
        Vec3 p_new = p_ + h * v_new;
        // Hard stops: the workspace box, per axis, inelastic.
        for (int i = 0; i < 3; ++i) {
            if (p_new[i] < params_.box_min[i] || p_new[i] > params_.box_max[i]) {
                p_new[i] = std::clamp(p_new[i], params_.box_min[i], params_.box_max[i]);
                v_new[i] = 0.0;
                ++stop_hits_;
            }
        }
        falcon::Legs trial;
        if (!falcon::leg_trig(geometry_, frames_, p_new, trial)) {
            // A leg at the end of its reach: the grip stops where it was.
            v_new.setZero();
            ++stop_hits_;
            v_ = v_new;
            continue;
        }
        p_ = p_new;
        v_ = v_new;
        legs = trial;
        falcon::jacobian(geometry_, frames_, legs, J_);
        moved = true;
    }
    // The arm angles of the last accepted substep (the encoders read them once per step).
    if (moved)
        for (int i = 0; i < 3; ++i) theta1_[i] = 2 * std::atan(legs[static_cast<std::size_t>(i)].t1);
}

}  // namespace teleop::falcon_emu
