#include "rt/app/hand_io.hpp"

#include <algorithm>

namespace teleop::app {

void HandIo::step(rt::Nanos now) noexcept {
    ++counters_.ticks;
    hand_.request(clock_.device_time(now));
    trace_strain(now);

    HandSample s;
    s.t = now;
    s.lineage = strain_lineage_;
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
    s.io_samples_dropped = counters_.samples_dropped;
    s.io_setpoints_missed = counters_.setpoint_releases - counters_.setpoints;
    if (!out_.try_push(s)) ++counters_.samples_dropped;
}

void HandIo::trace_strain(rt::Nanos now) noexcept {
    // A strain reply collected in this request(): the freshest finger's was requested `age` ago
    // (the driver's ages are device time; a difference is the same in loop time).
    const std::uint64_t replies = hand_.counters().strain_replies;
    if (replies == strain_replies_) return;
    strain_replies_ = replies;
    rt::Nanos age = hand_.digit(0).strain_age;
    for (int d = 1; d < kFingers; ++d) age = std::min(age, hand_.digit(d).strain_age);
    const rt::Nanos requested = now - age;
    const Sent* answered = nullptr;
    for (const Sent& e : sent_)
        if (e.at != 0 && e.at < requested && (answered == nullptr || e.at > answered->at)) answered = &e;
    strain_lineage_ = answered != nullptr && answered->lineage.master.grip != 0 ? answered->lineage : SlaveLineage{};
    if (strain_lineage_.master.grip != 0) strain_lineage_.strain_in = now;
}

void HandIo::apply_setpoint(rt::Nanos now) noexcept {
    ++counters_.setpoint_releases;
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
    Sent& e = sent_[sent_next_++ % sent_.size()];
    e.at = now;
    e.lineage = setpoint_.action == HandAction::kFollow ? setpoint_.lineage : SlaveLineage{};
    e.lineage.setpoint_out = now;
}

}  // namespace teleop::app
