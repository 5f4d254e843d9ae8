#include "rt/app/hand_io.hpp"

namespace teleop::app {

void HandIo::step(rt::Nanos now) noexcept {
    ++counters_.ticks;
    hand_.request(clock_.device_time(now));

    HandSample s;
    s.t = now;
    for (int d = 0; d < barrett::kDigits; ++d) {
        const barrett::DigitReading& r = hand_.digit(d);
        s.angle[static_cast<std::size_t>(d)] = r.angle;
        if (d < kFingers) {
            s.torque[static_cast<std::size_t>(d)] = r.torque;
            if (r.torque_valid) s.torque_valid |= static_cast<std::uint8_t>(1u << d);
        }
    }
    const barrett::HandCounters& c = hand_.counters();
    for (int d = 0; d < barrett::kDigits; ++d) {
        if (d < kFingers) s.strain_stuck[static_cast<std::size_t>(d)] = c.strain_stuck[d];
        s.position_jumps[static_cast<std::size_t>(d)] = c.position_jumps[d];
    }
    s.hand_state = static_cast<std::uint8_t>(hand_.state());
    s.fault = hand_.state() == barrett::HandState::kFault ? 1 : 0;
    if (!out_.try_push(s)) ++counters_.samples_dropped;
}

void HandIo::apply_setpoint() noexcept {
    if (latest(in_, setpoint_)) ++counters_.setpoints;
    switch (setpoint_.action) {
        case HandAction::kFollow:
            for (int d = 0; d < barrett::kDigits; ++d) {
                held_[static_cast<std::size_t>(d)] = setpoint_.target[static_cast<std::size_t>(d)];
                hand_.set_target(d, held_[static_cast<std::size_t>(d)]);
            }
            have_held_ = true;
            break;
        case HandAction::kHold:
            // Link-level hold: keep streaming the last targets, so a finger squeezing an object
            // keeps its force and nothing moves; before any target, hold where the fingers are.
            if (!have_held_) {
                for (int d = 0; d < barrett::kDigits; ++d) held_[static_cast<std::size_t>(d)] = hand_.digit(d).angle;
                have_held_ = true;
            }
            for (int d = 0; d < barrett::kDigits; ++d) hand_.set_target(d, held_[static_cast<std::size_t>(d)]);
            break;
        case HandAction::kIdle:
            if (applied_ != HandAction::kIdle) hand_.idle();
            break;
    }
    applied_ = setpoint_.action;
    hand_.send_setpoints();
}

}  // namespace teleop::app
