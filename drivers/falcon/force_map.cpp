#include "drivers/falcon/force_map.hpp"

#include <cmath>

namespace teleop::falcon {

std::string validate(const ForceMapConfig& c) {
    if (!(c.command_scale > 0.0) || !std::isfinite(c.command_scale))
        return "falcon command_scale must be a positive number of counts per N·m (default 10000), got " +
               std::to_string(c.command_scale);
    if (c.command_limit < 1 || c.command_limit > 32767)
        return "falcon command_limit must be in 1..32767 (int16 field; default 4095), got " +
               std::to_string(c.command_limit);
    return {};
}

bool force_to_commands(const Mat3& J, const Vec3& force, const ForceMapConfig& cfg,
                       MotorCommands& out) noexcept {
    out = MotorCommands{};
    if (!force.allFinite() || !J.allFinite()) return false;
    Mat3 Jinv;
    if (!invert(J, Jinv)) return false;
    return force_to_commands_from_inverse(Jinv, force, cfg, out);
}

namespace {

// Round to nearest, ties to even, as std::nearbyint in the default rounding mode, without its
// libm call (the tick's): adding and subtracting 1.5·2^52 leaves no fraction bits for |v| < 2^51.
inline double round_even(double v) noexcept {
    constexpr double k = 6755399441055744.0;  // 1.5·2^52
    return (v + k) - k;
}

}  // namespace

bool force_to_commands_from_inverse(const Mat3& Jinv, const Vec3& force, const ForceMapConfig& cfg,
                                    MotorCommands& out) noexcept {
    out = MotorCommands{};
    // τ = J⁻ᵀ·F, written out: each τ_i sums every input it depends on, so a NaN or infinity in
    // J⁻¹ or F (even times zero) makes the sum of |raw| below non-finite.
    double raw[3];
    for (int i = 0; i < 3; ++i)
        raw[i] = -cfg.command_scale * (Jinv(0, i) * force.x() + Jinv(1, i) * force.y() + Jinv(2, i) * force.z());
    const double a0 = std::fabs(raw[0]), a1 = std::fabs(raw[1]), a2 = std::fabs(raw[2]);
    if (!std::isfinite(a0 + a1 + a2)) return false;
    const double peak = a0 > a1 ? (a0 > a2 ? a0 : a2) : (a1 > a2 ? a1 : a2);
    const double limit = static_cast<double>(cfg.command_limit);
    if (peak > limit) {
        out.scale = limit / peak;
        out.saturated = true;
        for (double& r : raw) r *= out.scale;
    }
    for (int i = 0; i < 3; ++i) {
        double v = round_even(raw[i]);
        if (v > limit) v = limit;
        if (v < -limit) v = -limit;
        out.motor[static_cast<std::size_t>(i)] = static_cast<std::int16_t>(v);
    }
    return true;
}

Vec3 commands_to_force(const Mat3& J, const std::array<std::int16_t, 3>& motor,
                       double command_scale) noexcept {
    const Vec3 tau(-motor[0] / command_scale, -motor[1] / command_scale, -motor[2] / command_scale);
    return J.transpose() * tau;
}

}  // namespace teleop::falcon
