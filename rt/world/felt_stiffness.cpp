#include "rt/world/felt_stiffness.hpp"

#include <algorithm>

namespace teleop::world {

void SqueezeFit::add(double z, double f) noexcept {
    if (!std::isfinite(z) || !std::isfinite(f)) return;
    if (n_ == 0) {
        if (f < f_min_) return;
        z0_ = z;
    } else if (std::isnan(f_at_d_) && z >= z0_ + d_ && z > z_prev_) {
        // the crossing of onset + d, interpolated between the two samples around it
        const double a = (z0_ + d_ - z_prev_) / (z - z_prev_);
        f_at_d_ = f_prev_ + a * (f - f_prev_);
    }
    sz_ += z; sf_ += f; szz_ += z * z; szf_ += z * f;
    ++n_;
    f_peak_ = std::max(f_peak_, f);
    z_prev_ = z;
    f_prev_ = f;
}

SqueezeFeel SqueezeFit::end() const noexcept {
    SqueezeFeel s;
    s.points = n_;
    s.z_onset = z0_;
    s.f_peak = f_peak_;
    s.f_at_d = f_at_d_;
    const double n = n_;
    const double den = n * szz_ - sz_ * sz_;
    // den is n² times the variance of z: compare against a spread of 0.1 mm, not against 0
    if (n_ >= kMinPoints && den > n * n * 1e-8) {
        s.k_m = (n * szf_ - sz_ * sf_) / den;
        s.valid = true;
    }
    return s;
}

}  // namespace teleop::world
