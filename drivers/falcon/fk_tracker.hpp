// Forward kinematics that follows the grip from tick to tick (the driver's FK).
//
// With the arm angles measured, each knee is known, and each leg's closure is a torus about the
// axis through its knee parallel to the motor axis (docs/falcon.md, "FK"): not a sphere, so there
// is no closed form, but the torus equation itself is cheap (one square root per leg, no IK
// quadratic, no inverse trigonometry). The tracker solves the three torus equations by Newton,
// and the quantities one evaluation computes (the knee-to-grip vector, its length, the shin's
// v component) give at once the residual, the Newton matrix and the Stamper Jacobian that the
// force map's τ = J⁻ᵀ·F uses: one evaluation, shared. A tick starts from the kept solution moved
// by its kept J⁻¹·Δθ (a free first step), then takes full Newton steps until the residual,
// expressed as arm angle, is within tolerance; it is verified at the point reported.
#pragma once

#include "drivers/falcon/kinematics.hpp"

namespace teleop::falcon {

// The three legs' closure at a point p with the arm angles fixed: what one evaluation yields.
struct LegClosure {
    Vec3 g;       // torus residual per leg [m²]: (ρ − (d + e))² + (v + f)² − b², 0 on the leg's reach
    Mat3 G;       // ∂g/∂p, row per leg [m]
    Vec3 g_theta; // ∂g/∂θ1 per leg [m²/rad]; J = −diag(1/g_theta)·G (implicit function theorem)
    Vec3 err;     // g/g_theta: the arm-angle residual θ1_measured − θ1(p) to first order [rad]
    bool valid = false;  // the Falcon's branch on every leg: sinθ3 > 0 and the IK's root (g_theta < 0)
};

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

    // The closure at p for the arm angles of the last update (tests, bench).
    void closure(const Vec3& p, LegClosure& out) const noexcept;

private:
    void measure(int leg, double theta) noexcept;  // cos/sin of a new arm angle, and its knee
    bool settle_at(const Vec3& x, const LegClosure& at) noexcept;  // x kept; J, J⁻¹ there

    Geometry g_;
    LegFrames frames_;
    FkConfig cfg_;
    Vec3 guess_{0, 0, 0.11};
    bool have_base_ = false;  // x_, J_, Jinv_, theta_base_ describe one solution
    bool solved_ = false;
    bool inverse_ok_ = false;
    Vec3 x_{0, 0, 0.11};
    Vec3 theta_base_{0, 0, 0};  // the measured angles x_ solves
    Mat3 J_ = Mat3::Identity(), Jinv_ = Mat3::Identity();
    double theta_meas_[3] = {NAN, NAN, NAN};
    double cos1_[3] = {1, 1, 1}, sin1_[3] = {0, 0, 0};  // of theta_meas_
    double knee_u_[3] = {0, 0, 0}, knee_w_[3] = {0, 0, 0};  // a·cosθ1 − c, a·sinθ1 (leg frame)
    int incremental_[3] = {0, 0, 0};  // updates of cos1_/sin1_ since their last exact sin, cos
};

}  // namespace teleop::falcon
