// Joint velocity for the Hunt-Crossley regressor x^n * x_dot (Eq. 4). The encoder angle is fine
// (about 1.2e-5 rad per tick) but a one-tick difference of it at 1 kHz is still coarse, so the
// velocity is the least-squares slope of the last W angles: exact for a ramp, noise down by about
// W^1.5 against the one-tick difference, lag (W-1)/2 ticks. Fixed-size ring, no allocation.
#pragma once

#include <array>

namespace teleop::control {

class WindowSlope {
public:
    static constexpr int kMaxWindow = 64;

    // window: 2..kMaxWindow samples (validated by EstimatorConfig), rate_hz: samples per second.
    WindowSlope(int window, double rate_hz) noexcept;

    void reset() noexcept;
    void push(double value) noexcept;
    // d(value)/dt in units per second over the samples held (0 with fewer than two).
    double slope() const noexcept;
    int count() const noexcept { return count_; }

private:
    std::array<double, kMaxWindow> ring_{};
    int window_;
    double rate_hz_;
    int head_ = 0;   // next slot to write
    int count_ = 0;
};

}  // namespace teleop::control
