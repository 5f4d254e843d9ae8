#include "control/stiffness.hpp"

#include <cmath>

namespace teleop::control {

ObjectStiffness aggregate_stiffness(const std::array<HcEstimate, kFingers>& estimates,
                                    const std::array<bool, kFingers>& touched,
                                    const MappingConfig& mapping) noexcept {
    ObjectStiffness out;
    double sum = 0.0, var = 0.0;
    for (int i = 0; i < kFingers; ++i) {
        const auto u = static_cast<std::size_t>(i);
        const HcEstimate& e = estimates[u];
        if (!touched[u] || !e.converged || !std::isfinite(e.stiffness) || e.stiffness <= 0.0) continue;
        sum += e.stiffness;
        const double sd = e.stiffness * e.stiffness_rel_std;
        var += sd * sd;
        ++out.fingers;
    }
    if (out.fingers == 0) return out;
    out.valid = true;
    out.ks_si = sum / out.fingers;                     // Eq. (6)
    out.ks_paper = mapping.ks_to_paper(out.ks_si);     // the one SI -> paper-scale conversion
    out.rel_std = std::sqrt(var) / out.fingers / out.ks_si;
    return out;
}

}  // namespace teleop::control
