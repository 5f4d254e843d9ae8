// Object stiffness K_s from the fingers' estimates (Eq. 6), in SI and in the paper's scale.
#pragma once

#include <array>

#include "control/config.hpp"
#include "control/hc_estimator.hpp"

namespace teleop::control {

struct ObjectStiffness {
    bool valid = false;      // K_s converged: rel_std <= the estimators' converged_rel_std
    int fingers = 0;         // N of Eq. (6): contacting fingers with a usable estimate
    double ks_si = 0.0;      // the configured measure, SI (N*m/rad for the secant, N*m/rad^n for k)
    double ks_paper = 0.0;   // the same in the scale of Eq. (14) (median Exp. 2 object = 400)
    double rel_std = 1e9;    // 1-sigma relative standard deviation of the mean
};

// Eq. (6): K_s = (1/N) sum k_i over the fingers that touched the object and have a usable
// estimate (HcEstimate::usable; one that touched too briefly is left out, and said so by
// `fingers`). Valid when the mean's own 1-sigma is within the convergence bar.
ObjectStiffness aggregate_stiffness(const std::array<HcEstimate, kFingers>& estimates,
                                    const std::array<bool, kFingers>& touched,
                                    const MappingConfig& mapping) noexcept;

}  // namespace teleop::control
