// Cartesian force at the grip → the three motor command words (fact sheet §4).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "drivers/falcon/kinematics.hpp"

namespace teleop::falcon {

struct ForceMapConfig {
    // command_i = −command_scale · τ_i with τ in N·m: libnifalcon's 10000 ("the number that made the
    // black box match the falcon outputs"); negative F_z gives positive commands, as in Novint's
    // captures.
    double command_scale = 10000.0;
    // ±4095 is inferred from Novint captures (12 bit), unconfirmed as the firmware's own limit.
    int command_limit = 4095;
};

// Empty string when the values are usable, else what to fix (config boundary).
std::string validate(const ForceMapConfig& c);

struct MotorCommands {
    std::array<std::int16_t, 3> motor{};
    bool saturated = false;  // all three were scaled down together
    double scale = 1.0;      // factor applied (1 when not saturated)
};

// τ = J⁻ᵀ·F (virtual work with θ̇1 = J·ṗ), then −scale·τ; if the busiest motor exceeds the
// limit, all three are scaled by the same factor so the force keeps its direction. False (and
// zero commands) when J is singular or F is not finite.
bool force_to_commands(const Mat3& J, const Vec3& force, const ForceMapConfig& cfg,
                       MotorCommands& out) noexcept;
// The same from J⁻¹ (the driver's FK keeps it): no inversion in the tick.
bool force_to_commands_from_inverse(const Mat3& J_inverse, const Vec3& force, const ForceMapConfig& cfg,
                                    MotorCommands& out) noexcept;

// The inverse, used by the emulator and by tests: commands → force at the grip, F = Jᵀ·τ.
Vec3 commands_to_force(const Mat3& J, const std::array<std::int16_t, 3>& motor,
                       double command_scale) noexcept;

}  // namespace teleop::falcon
