// Falcon kinematics after Stamper's thesis (1997) with libnifalcon's parameters (fact sheet §5).
// Frame: origin at the base's fixed frame, x right, y up, z out of the device toward the user.
// Joint variable per leg i: θ1 = the motor-driven arm angle the encoder measures.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Dense>

namespace teleop::falcon {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

struct Geometry {
    double a = 0.060;     // thigh: leg base to knee [m]
    double b = 0.1025;    // shin parallelogram side [m]
    double c = 0.01443;   // shin attachment to end-effector centre, u [m]
    double d = 0.01125;   // shin to end-effector joint [m]
    double e = 0.01125;   // knee to shin joint [m]
    double f = -0.025;    // shin attachment to end-effector centre, v [m]
    double r = 0.0400;    // fixed frame origin to leg base, u [m]
    double s = -0.02309;  // fixed frame origin to leg base, v [m]
    // Leg angles in the XY plane: π/2+15°, −π/6+15°, −5π/6+15° (arm 1 top, then clockwise).
    std::array<double, 3> phi{1.8325957145940461, -0.2617993877991494, -2.3561944901923448};
};

struct LegAngles {
    double theta1 = 0, theta2 = 0, theta3 = 0;
    // cos/sin of the three, as the IK finds them (the Jacobian reuses them: no more trig), and
    // t = tan(θ1/2), the root of the IK's quadratic.
    double c1 = 1, s1 = 0, c2 = 1, s2 = 0, c3 = 1, s3 = 0, t1 = 0;
    double uc = 0, reach = 0;  // u + c and d + e + b·sinθ3: what leg_t leaves for finish_legs
};
using Legs = std::array<LegAngles, 3>;

// cos φ_i, sin φ_i of the three legs, computed once from a Geometry: the 1 kHz tick and the
// emulator's substeps then take no sine or cosine of a constant.
struct LegFrames {
    std::array<double, 3> cos_phi{1, 1, 1}, sin_phi{0, 0, 0};
    LegFrames() = default;
    explicit LegFrames(const Geometry& g) noexcept;
};

// Encoders: 320 slots ×4 quadrature = 1280 counts per motor turn, capstan 0.01425 m driving a
// 0.110 m sector: 0.0364347°/count (the fact sheet's 0.036435° rounded); 35° at count 0.
inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kRadPerCount = 2.0 * kPi * 0.01425 / (1280.0 * 0.110);
inline constexpr double kThetaAtZero = 35.0 * kPi / 180.0;

inline double encoder_to_theta(std::int16_t counts) noexcept { return kThetaAtZero + counts * kRadPerCount; }
inline double theta_to_counts(double theta) noexcept { return (theta - kThetaAtZero) / kRadPerCount; }

// Inverse kinematics, all three joint angles of each leg. False when p is out of reach (a
// square root or arccos argument out of range); `legs` is then unspecified.
bool inverse_kinematics(const Geometry& g, const Vec3& p, Legs& legs) noexcept;
bool arm_angles(const Geometry& g, const Vec3& p, Vec3& theta1) noexcept;
// The same without inverse trigonometry: fills t1 and the cosines and sines only (θ1..θ3 are
// left NaN); what the FK solver, the Jacobian and the emulator's mechanism need.
bool leg_trig(const Geometry& g, const LegFrames& fr, const Vec3& p, Legs& legs) noexcept;
// leg_trig in two halves: leg_t finds t1, c3, s3 and checks the reach (one division and two
// square roots per leg; the FK's check of a cold start); finish_legs adds c1, s1, c2, s2.
bool leg_t(const Geometry& g, const LegFrames& fr, const Vec3& p, Legs& legs) noexcept;
void finish_legs(const Geometry& g, Legs& legs) noexcept;

// Stamper eq. 4.11-4.13: θ̇1 = J·ṗ [rad/m], row i = JF_i / JI_i with
// JF_i = [cosθ2 sinθ3 cosφ − cosθ3 sinφ, cosθ3 cosφ + cosθ2 sinθ3 sinφ, sinθ2 sinθ3],
// JI_i = a·sin(θ2 − θ1)·sinθ3. (libnifalcon writes sin²θ2 in the third column: a bug.)
void jacobian(const Geometry& g, const Legs& legs, Mat3& J) noexcept;
void jacobian(const Geometry& g, const LegFrames& fr, const Legs& legs, Mat3& J) noexcept;
bool jacobian(const Geometry& g, const Vec3& p, Mat3& J) noexcept;

struct FkConfig {
    int max_iterations = 20;
    double tolerance_rad = 1e-7;  // ‖θ1(p) − θ1_measured‖ (to first order) at which p counts as found
    int max_halvings = 12;        // step halvings per iteration before giving up
    double max_step_m = 0.02;     // trust region: Newton steps far from the solution overshoot
};

struct FkResult {
    bool converged = false;
    int iterations = 0;
    double residual_rad = 0;  // final ‖Δθ1‖
};

// Forward kinematics by damped Newton on the legs' tori from `guess`: a one-shot FkTracker (fk_tracker.hpp) reset
// to `guess`. `p` is written only when converged; otherwise the caller learns it (libnifalcon
// silently keeps the old position). `J_out`, if given, receives the Jacobian at the solution.
FkResult forward_kinematics(const Geometry& g, const Vec3& theta1, const Vec3& guess, Vec3& p,
                            const FkConfig& cfg = {}, Mat3* J_out = nullptr) noexcept;

// Closed-form 3×3 inverse; false when J is (numerically) singular.
bool invert(const Mat3& J, Mat3& inverse) noexcept;

}  // namespace teleop::falcon
