// Unit conversions at the puck boundary (shared/docs/barretthand-can.md §5): motor counts <-> joint
// radians by the gear ratios, strain-gauge counts <-> joint torque by a configured calibration.
#pragma once

#include <cmath>
#include <cstdint>

namespace teleop::barrett {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kCountsPerRev = 4096.0;  // CTS of the hand pucks
inline constexpr double kInnerRatio = 125.0;      // motor -> inner link
inline constexpr double kSpreadRatio = 17.5;      // motor -> spread
inline constexpr double kSecondaryRatio = 50.0;   // secondary encoder -> inner link
inline constexpr double kOuterRatio = 375.0;      // outer relative to inner

inline constexpr double kInnerCountsPerRad = kCountsPerRev * kInnerRatio / (2.0 * kPi);   // 81 487
inline constexpr double kSpreadCountsPerRad = kCountsPerRev * kSpreadRatio / (2.0 * kPi);  // 11 408
inline constexpr double kSecondaryCountsPerRad = kCountsPerRev * kSecondaryRatio / (2.0 * kPi);

inline constexpr double kInnerMax = 140.0 * kPi / 180.0;  // joint limits
inline constexpr double kSpreadMax = kPi;

// 22-bit packed positions limit what a SET P may carry.
inline constexpr std::int32_t kMaxCounts = (1 << 21) - 1;

inline double counts_to_rad(std::int32_t counts, double counts_per_rad) noexcept {
    return static_cast<double>(counts) / counts_per_rad;
}

inline std::int32_t rad_to_counts(double rad, double counts_per_rad) noexcept {
    double c = std::round(rad * counts_per_rad);
    if (!(c == c)) c = 0.0;  // NaN
    if (c > kMaxCounts) c = kMaxCounts;
    if (c < -kMaxCounts) c = -kMaxCounts;
    return static_cast<std::int32_t>(c);
}

// Strain gauge raw (12-bit, mid-scale ~2048) <-> joint torque. The factory gives no figure
// (fact sheet §5, UNCONFIRMED); the default is the ±1 N·m sensor spread over 4096 counts.
struct StrainCalibration {
    double offset_counts = 2048.0;
    double nm_per_count = 2.0 / 4096.0;

    double to_torque(std::int32_t raw) const noexcept {
        return (static_cast<double>(raw) - offset_counts) * nm_per_count;
    }
    // The inverse, rounded and saturated to 0..4095 like the sensor.
    std::int32_t to_raw(double torque) const noexcept {
        double c = std::round(offset_counts + torque / nm_per_count);
        if (!(c == c)) c = offset_counts;
        if (c < 0.0) c = 0.0;
        if (c > 4095.0) c = 4095.0;
        return static_cast<std::int32_t>(c);
    }
};

inline constexpr std::int32_t kStrainMax = 4095;

// Breakaway (TorqueSwitch): the motor keeps turning while the inner link, read by the secondary
// encoder, has stopped. Nominal motor/secondary count ratio is 125/50 = 2.5; OWD's threshold is
// 9500 counts (~5 % of range).
inline bool breakaway(std::int32_t motor, std::int32_t secondary, std::int32_t threshold) noexcept {
    return static_cast<double>(motor) - 2.5 * static_cast<double>(secondary) > threshold;
}

}  // namespace teleop::barrett
