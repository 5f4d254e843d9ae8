#include "control/velocity.hpp"

namespace teleop::control {

WindowSlope::WindowSlope(int window, double rate_hz) noexcept
    : window_(window < 2 ? 2 : (window > kMaxWindow ? kMaxWindow : window)), rate_hz_(rate_hz) {}

void WindowSlope::reset() noexcept {
    head_ = 0;
    count_ = 0;
}

void WindowSlope::push(double value) noexcept {
    ring_[static_cast<std::size_t>(head_)] = value;
    head_ = (head_ + 1) % window_;
    if (count_ < window_) ++count_;
}

double WindowSlope::slope() const noexcept {
    if (count_ < 2) return 0.0;
    // Oldest sample first: index i = 0..m-1 in ticks. Subtracting the newest value keeps the sums
    // well conditioned when the angle is large and the motion small.
    const int m = count_;
    const int oldest = (head_ - m + window_) % window_;
    const double ref = ring_[static_cast<std::size_t>((head_ - 1 + window_) % window_)];
    const double ibar = 0.5 * (m - 1);
    double sxy = 0.0, sxx = 0.0;
    for (int i = 0; i < m; ++i) {
        const double y = ring_[static_cast<std::size_t>((oldest + i) % window_)] - ref;
        const double di = i - ibar;
        sxy += di * y;
        sxx += di * di;
    }
    return sxy / sxx * rate_hz_;
}

}  // namespace teleop::control
