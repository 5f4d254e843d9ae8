#include "control/force_map.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::control {

ForceMapper::ForceMapper(const ForceConfig& force, const MappingConfig& mapping) noexcept
    : cfg_(force), close_sign_(mapping.close_sign) {}

FalconForce ForceMapper::tick(const std::array<double, kFingers>& finger_force_n) noexcept {
    double sum = 0.0;
    for (double f : finger_force_n) {
        if (!std::isfinite(f)) {
            ++counters_.bad_input;
            continue;
        }
        if (f >= cfg_.finger_force_clamp_n) ++counters_.finger_clamped;
        // F_si < 15 N (§3.3); a pulling (negative) reading is strain-gauge offset, not contact.
        sum += std::clamp(f, 0.0, cfg_.finger_force_clamp_n);
    }
    double f_m = cfg_.k_f * sum / kFingers;  // Eq. (12): divided by 3, the paper's isotropic-grasp mean
    if (f_m > cfg_.falcon_force_limit_n) {
        ++counters_.falcon_limited;
        f_m = cfg_.falcon_force_limit_n;
    }
    FalconForce out;
    out.f_m = f_m;
    out.fz = -close_sign_ * f_m;  // pushes the grip back, against closing
    return out;
}

}  // namespace teleop::control
