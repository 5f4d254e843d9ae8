#include "control/stiffness.hpp"

#include <cmath>

namespace teleop::control {

ObjectStiffness aggregate_stiffness(const std::array<HcEstimate, kFingers>& estimates,
                                    const std::array<bool, kFingers>& touched,
                                    const MappingConfig& mapping) noexcept {
    ObjectStiffness out;
    double sum = 0.0, var = 0.0, target = 0.0;
    for (int i = 0; i < kFingers; ++i) {
        const auto u = static_cast<std::size_t>(i);
        const HcEstimate& e = estimates[u];
        if (!touched[u] || !e.usable || !std::isfinite(e.stiffness) || e.stiffness <= 0.0) continue;
        sum += e.stiffness;
        const double sd = e.stiffness * e.stiffness_rel_std;
        var += sd * sd;  // the fingers' noise is their own: independent
        target = e.target_rel_std;
        ++out.fingers;
    }
    if (out.fingers == 0) return out;
    out.ks_si = sum / out.fingers;                     // Eq. (6)
    out.ks_paper = mapping.ks_to_paper(out.ks_si);     // the one SI -> paper-scale conversion
    out.rel_std = std::sqrt(var) / out.fingers / out.ks_si;
    // The object's K_s is what sets k_p, so the convergence bar applies to it, not to each finger:
    // a 2 N, 1 s hold leaves one finger's 1-sigma at 4-8 % on the stiff objects, and judging each
    // alone kept only the fingers whose k came out high (the relative sigma is smaller there).
    out.valid = out.rel_std <= target;
    return out;
}

}  // namespace teleop::control
