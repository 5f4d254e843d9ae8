#include "control/contact.hpp"

#include <cmath>

namespace teleop::control {

ContactDetector::ContactDetector(const ContactConfig& cfg) noexcept : cfg_(cfg) {
    if (cfg_.filter_window < 1) cfg_.filter_window = 1;
    if (cfg_.filter_window > kMax) cfg_.filter_window = kMax;
    reset();
}

void ContactDetector::reset() noexcept {
    head_ = count_ = 0;
    sum_ = filtered_ = 0.0;
    candidate_ = contact_angle_ = 0.0;
    in_contact_ = false;
    has_candidate_ = false;
}

ContactDetector::Edge ContactDetector::update(double joint_torque, double joint_angle) noexcept {
    if (!std::isfinite(joint_torque) || !std::isfinite(joint_angle)) {
        ++bad_input_;
        return Edge::none;
    }
    const int w = cfg_.filter_window;
    const auto h = static_cast<std::size_t>(head_);
    if (count_ == w) sum_ -= torque_[h];  // moving average: drop the oldest
    else ++count_;
    torque_[h] = joint_torque;
    angle_[h] = joint_angle;
    sum_ += joint_torque;
    head_ = (head_ + 1) % w;
    filtered_ = sum_ / count_;
    // The moving average lags by (count-1)/2 ticks; the angle of its centre matches it.
    const int centre = (head_ - 1 - (count_ - 1) / 2 + 2 * w) % w;
    const double aligned_angle = angle_[static_cast<std::size_t>(centre)];
    if (!in_contact_) {
        if (filtered_ < cfg_.off_torque) {
            candidate_ = aligned_angle;
            has_candidate_ = true;
        }
        if (filtered_ > cfg_.on_torque) {
            in_contact_ = true;
            contact_angle_ = has_candidate_ ? candidate_ : aligned_angle;  // loaded from the start
            ++touches_;
            return Edge::touched;
        }
    } else if (filtered_ < cfg_.off_torque) {
        in_contact_ = false;
        candidate_ = aligned_angle;
        has_candidate_ = true;
        return Edge::released;
    }
    return Edge::none;
}

Coordination coordinate(const std::array<bool, kFingers>& selected,
                        const std::array<bool, kFingers>& in_contact) noexcept {
    Coordination c;
    bool all = true, any_selected = false;
    for (int i = 0; i < kFingers; ++i) {
        const auto u = static_cast<std::size_t>(i);
        if (selected[u]) {
            any_selected = true;
            all = all && in_contact[u];
            c.any_touching = c.any_touching || in_contact[u];
        }
    }
    c.all_touching = any_selected && all;
    for (int i = 0; i < kFingers; ++i) {
        const auto u = static_cast<std::size_t>(i);
        // §3.3: a touching finger waits for the others; unselected fingers do not move at all,
        // so they neither wait nor hold the others back.
        c.may_close[u] = selected[u] && (!in_contact[u] || c.all_touching);
    }
    return c;
}

}  // namespace teleop::control
