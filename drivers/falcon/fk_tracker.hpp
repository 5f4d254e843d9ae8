// Forward kinematics that follows the grip from tick to tick (the driver's FK).
//
// Each leg's constraint is a torus, not a sphere (docs/falcon.md, "Why not closed form"), so the
// FK stays numerical: damped Newton on the arm angles. What makes it cheap is what it keeps
// between ticks: the last solution, its legs' cosines and sines, its Jacobian and inverse. A tick
// starts with a Newton step from there at no cost (no IK, no inversion), takes further steps
// with the same inverse (a chord step) while each one cuts the residual at least a hundredfold, and
// computes a fresh Jacobian only at the solution, which the force map then uses as it is.
// Arm angles are compared through t = tan(θ1/2), the root of the IK's quadratic, so an IK
// evaluation has no inverse trigonometry, and the measured angles' t follow from the last tick's
// by the tangent addition formula (a tan afresh every 1024 ticks).
#pragma once

#include "drivers/falcon/kinematics.hpp"

namespace teleop::falcon {

class FkTracker {
public:
    FkTracker(const Geometry& g, const FkConfig& cfg) noexcept : g_(g), frames_(g), cfg_(cfg) {}

    // Forget the previous solution; the next update starts from `guess`.
    void reset(const Vec3& guess) noexcept;
    // Solve for the measured arm angles θ1 [rad]. On convergence position(), jacobian() and
    // jacobian_inverse() describe the new solution; otherwise they keep the last one.
    FkResult update(const Vec3& theta1) noexcept;

    bool solved() const noexcept { return solved_; }  // position() is a converged solution
    const Vec3& position() const noexcept { return x_; }
    const Mat3& jacobian() const noexcept { return J_; }
    // J⁻¹ at position(); valid when inverse_ok() (J not singular there).
    const Mat3& jacobian_inverse() const noexcept { return Jinv_; }
    bool inverse_ok() const noexcept { return inverse_ok_; }
    const Geometry& geometry() const noexcept { return g_; }
    const LegFrames& frames() const noexcept { return frames_; }

private:
    bool settle_at(const Vec3& x, int legs) noexcept;  // x and legs_[legs] kept; J, J⁻¹ there
    Vec3 residual(const Legs& legs) const noexcept;             // θ1 measured − θ1(legs)
    void measure(int leg, double theta) noexcept;                // t_meas_ for a new angle

    Geometry g_;
    LegFrames frames_;
    FkConfig cfg_;
    Vec3 guess_{0, 0, 0.11};
    bool have_base_ = false;  // x_, legs_, J_, Jinv_ describe one point
    bool solved_ = false;
    bool inverse_ok_ = false;
    Vec3 x_{0, 0, 0.11};
    Legs legs_[2]{};  // legs_[base_] at x_; the other is the scratch for trials
    int base_ = 0;
    Mat3 J_ = Mat3::Identity(), Jinv_ = Mat3::Identity();
    double theta_meas_[3] = {NAN, NAN, NAN};
    double t_meas_[3] = {0, 0, 0};  // tan(θ1/2) of theta_meas_
    int incremental_[3] = {0, 0, 0};  // updates of t_meas_ since its last exact tan
};

}  // namespace teleop::falcon
