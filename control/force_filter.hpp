// The force the operator feels comes from a shorter moving mean than contact detection's (issue 11
// §1, docs/felt.md): each tick of lag between the finger and the Falcon is a tick the rendered
// spring pushes against a grip that has moved, and with the hand's own spring the egg's squeeze
// rang at 8 Hz and lost a third of its felt K_m. Contact keeps its 20 ticks (false touches).
#pragma once

#include <array>
#include <cmath>

namespace teleop::control {

class MovingMean {
public:
    static constexpr int kMax = 64;
    explicit MovingMean(int window) noexcept : window_(window < 1 ? 1 : window > kMax ? kMax : window) {}
    // A non-finite sample is skipped (the last mean stands).
    double update(double x) noexcept {
        if (!std::isfinite(x)) return mean_;
        if (count_ == window_) sum_ -= ring_[static_cast<std::size_t>(head_)];
        else ++count_;
        ring_[static_cast<std::size_t>(head_)] = x;
        sum_ += x;
        head_ = (head_ + 1) % window_;
        mean_ = sum_ / count_;
        return mean_;
    }
    double mean() const noexcept { return mean_; }

private:
    int window_;
    std::array<double, kMax> ring_{};
    int head_ = 0, count_ = 0;
    double sum_ = 0.0, mean_ = 0.0;
};

}  // namespace teleop::control
