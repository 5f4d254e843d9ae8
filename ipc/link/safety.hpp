// The decision the applications take from the link, as a small state machine:
//
//   kDown --handshake completes--> kUp --lost_after cycles without a fresh packet--> kLost
//   kLost --a *new* session (fresh handshake, higher epoch)--> kUp
//
// kDown and kLost are safe states: the slave holds its fingers where they are, the master ramps its
// force feedback to zero. Nothing in kLost looks at old-session packets (the endpoint drops them),
// so the only way back to kUp is a new epoch, and `resync` tells the application to take its
// current state as the new reference instead of jumping to the peer's first command.
#pragma once

#include <cstdint>

#include "rt/time.hpp"

namespace teleop::link {

enum class LinkState : std::uint8_t { kDown, kUp, kLost };

const char* to_string(LinkState s) noexcept;

// Linear ramp of the master's force-feedback scale between 0 and 1; down on loss, up again (same
// rate) after a fresh handshake so force does not jump back either.
class ForceRamp {
public:
    explicit ForceRamp(rt::Nanos ramp_time = 100 * rt::kMillisecond) noexcept;
    // Advances to `now` towards 1 (up) or 0 (!up); returns the scale to multiply the force by.
    double step(rt::Nanos now, bool up) noexcept;
    double scale() const noexcept { return scale_; }
    void reset(double scale = 0.0) noexcept;

private:
    rt::Nanos ramp_time_;
    rt::Nanos last_ = 0;
    bool started_ = false;
    double scale_ = 0.0;
};

struct SafetyDecision {
    LinkState state = LinkState::kDown;
    bool follow = false;      // slave: apply the master's commands; otherwise hold
    double force_scale = 0;   // master: multiply the force feedback by this
    bool resync = false;      // first cycle of a new session: re-reference, do not jump
    // Set by the endpoint: the newest peer payload of this session is at most one loss window old.
    // The master renders force only from such a report; nothing older is ever used.
    bool peer_current = false;
    rt::Nanos peer_age = -1;  // ns since that payload arrived; -1 when this session has none yet
};

class SafetyGate {
public:
    explicit SafetyGate(rt::Nanos ramp_time = 100 * rt::kMillisecond) noexcept : ramp_(ramp_time) {}
    // `epoch` counts completed handshakes; it must grow for kLost to turn into kUp.
    SafetyDecision update(rt::Nanos now, bool established, bool lost, std::uint64_t epoch) noexcept;
    LinkState state() const noexcept { return state_; }
    std::uint64_t losses() const noexcept { return losses_; }

private:
    LinkState state_ = LinkState::kDown;
    std::uint64_t epoch_ = 0;     // epoch of the session we are (or were) up in
    std::uint64_t losses_ = 0;
    ForceRamp ramp_;
};

}  // namespace teleop::link
