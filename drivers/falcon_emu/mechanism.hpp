// The Falcon's mechanism as the emulator's physics: the grip is a point mass (the arms' inertia
// lumped at the grip) moved by the motor force (commands → τ → F = Jᵀτ through the same
// kinematics as the driver), the operator's hand (a spring-damper pulling toward a reference
// trajectory, so a rendered force pushes back on the hand), Coulomb and viscous friction, and
// hard stops where the legs run out of reach or leave the workspace box.
#pragma once

#include <array>
#include <cstdint>

#include "drivers/falcon/force_map.hpp"
#include "drivers/falcon/kinematics.hpp"

namespace teleop::falcon_emu {

using falcon::Mat3;
using falcon::Vec3;

struct MechanismParams {
    // [inference] no source gives the Falcon's effective mass or friction; these are plausible
    // for a light delta with capstan drives.
    double mass = 0.12;           // effective mass at the grip [kg]
    double coulomb = 0.10;        // Coulomb friction [N]
    double viscous = 0.5;         // viscous friction [N·s/m]
    double command_scale = 10000; // counts per N·m, as the driver's ForceMapConfig
    int motor_limit = 4095;       // the amplifier clips each motor here (force saturation)
    Vec3 box_min{-0.06, -0.06, 0.072};
    Vec3 box_max{0.06, 0.06, 0.178};
    int substeps = 10;            // per step() call
};

struct HandParams {
    double stiffness = 300.0;  // grip of a relaxed hand [N/m]
    double damping = 3.0;      // [N·s/m]
    bool holding = true;       // false: the grip is let go
};

class Mechanism {
public:
    explicit Mechanism(const falcon::Geometry& g = {}, const MechanismParams& p = {}) noexcept;

    void reset(const Vec3& position) noexcept;
    // Advances by dt [s] with the given motor words and hand reference.
    void advance(double dt, const std::array<std::int16_t, 3>& motor, const Vec3& hand_ref,
                 const Vec3& hand_ref_velocity, const HandParams& hand) noexcept;

    const Vec3& position() const noexcept { return p_; }
    const Vec3& velocity() const noexcept { return v_; }
    const Vec3& motor_force() const noexcept { return motor_force_; }  // applied by the motors [N]
    const Vec3& hand_force() const noexcept { return hand_force_; }    // hand on grip [N]
    const Vec3& arm_angles() const noexcept { return theta1_; }
    std::uint64_t stop_hits() const noexcept { return stop_hits_; }
    // Motor force for given words at the current pose (what the grip would feel).
    Vec3 force_for(const std::array<std::int16_t, 3>& motor) const noexcept;
    MechanismParams& params() noexcept { return params_; }
    const falcon::Geometry& geometry() const noexcept { return geometry_; }

private:
    falcon::Geometry geometry_;
    falcon::LegFrames frames_;  // cos/sin φ once, not per substep
    MechanismParams params_;
    Vec3 p_{0, 0, 0.11}, v_{0, 0, 0};
    Vec3 motor_force_{0, 0, 0}, hand_force_{0, 0, 0}, theta1_{0, 0, 0};
    Mat3 J_ = Mat3::Identity();
    std::uint64_t stop_hits_ = 0;
};

}  // namespace teleop::falcon_emu
