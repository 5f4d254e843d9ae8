#include "ipc/link/safety.hpp"

#include <algorithm>

namespace teleop::link {

const char* to_string(LinkState s) noexcept {
    switch (s) {
    case LinkState::kDown: return "down";
    case LinkState::kUp: return "up";
    case LinkState::kLost: return "lost";
    }
    return "?";
}

ForceRamp::ForceRamp(rt::Nanos ramp_time) noexcept : ramp_time_(std::max<rt::Nanos>(ramp_time, 1)) {}

void ForceRamp::reset(double scale) noexcept {
    scale_ = std::clamp(scale, 0.0, 1.0);
    started_ = false;
}

double ForceRamp::step(rt::Nanos now, bool up) noexcept {
    const rt::Nanos dt = started_ ? std::max<rt::Nanos>(now - last_, 0) : 0;
    started_ = true;
    last_ = now;
    const double delta = static_cast<double>(dt) / static_cast<double>(ramp_time_);
    scale_ = up ? std::min(1.0, scale_ + delta) : std::max(0.0, scale_ - delta);
    return scale_;
}

SafetyDecision SafetyGate::update(rt::Nanos now, bool established, bool lost,
                                  std::uint64_t epoch) noexcept {
    SafetyDecision d;
    switch (state_) {
    case LinkState::kDown:
        if (established && !lost) {
            state_ = LinkState::kUp;
            epoch_ = epoch;
            d.resync = true;
        }
        break;
    case LinkState::kUp:
        if (lost || !established || epoch != epoch_) {
            // A different epoch while up means the peer re-handshook behind our back: treat it as
            // a loss first, so the new session starts with a resync like any other.
            state_ = LinkState::kLost;
            ++losses_;
        }
        break;
    case LinkState::kLost:
        if (established && !lost && epoch > epoch_) {
            state_ = LinkState::kUp;
            epoch_ = epoch;
            d.resync = true;
        }
        break;
    }
    d.state = state_;
    d.follow = state_ == LinkState::kUp;
    d.force_scale = ramp_.step(now, d.follow);
    return d;
}

}  // namespace teleop::link
