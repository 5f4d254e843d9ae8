#include "tools/experiment/staircase.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::experiment {

void Staircase::record(bool correct) noexcept {
    if (done()) return;
    ++trials_;
    const int dir = correct ? -1 : +1;
    // a reversal is the level at which the direction of travel turns
    if (direction_ != 0 && dir != direction_) reversal_levels_.push_back(delta_);
    direction_ = dir;
    if (!done()) delta_ = std::clamp(delta_ + dir * c_.step, c_.min, c_.max);
}

double Staircase::kmrc() const noexcept {
    if (!converged()) return NAN;
    double s = 0;
    for (int i = 0; i < c_.reversals; ++i) s += reversal_levels_[static_cast<std::size_t>(i)];
    return s / c_.reversals / c_.reference_kp;
}

}  // namespace teleop::experiment
