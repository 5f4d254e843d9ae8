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

bool force_to_commands_from_inverse(const Mat3& Jinv, const Vec3& force, const ForceMapConfig& cfg,
                                    MotorCommands& out) noexcept {
    out = MotorCommands{};
    if (!force.allFinite() || !Jinv.allFinite()) return false;
    const Vec3 tau = Jinv.transpose() * force;  // τ = J⁻ᵀ·F
    Vec3 raw = -cfg.command_scale * tau;
    const double peak = raw.cwiseAbs().maxCoeff();
    const double limit = static_cast<double>(cfg.command_limit);
    if (!std::isfinite(peak)) return false;
    if (peak > limit) {
        out.scale = limit / peak;
        out.saturated = true;
        raw *= out.scale;
    }
    for (int i = 0; i < 3; ++i) {
        double v = std::nearbyint(raw[i]);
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
