#include "drivers/hand_emu/strain_gauge.hpp"

#include <cmath>

namespace teleop::hand_emu {

std::int32_t StrainGauge::quantise(double torque) noexcept {
    double c = std::floor(kMid + torque * (4096.0 / (2.0 * kRange)) + 0.5);
    if (!(c == c)) c = kMid;
    if (c < 0.0) c = 0.0;
    if (c > 4095.0) c = 4095.0;
    return static_cast<std::int32_t>(c);
}

}  // namespace teleop::hand_emu
