// Rate-limited log lines for the link's life events, kept off the hot path the way DropReporter
// does it: the link thread only counts (LinkCounters); a non-real-time thread (teleopd's 10 Hz
// chores) calls poll() and gets at most one line per kind of event per period:
//   link: session up (epoch 3, peer 10.0.0.1:5001)         link: resumed: session up (...)
//   link: lost (timeout: no fresh packet within the loss window)   link: lost (gap: ...)
//   link: session replaced by a proven new handshake (the peer restarted)
//   link: safe state entered (slave holds, master force zero)      link: safe state left
//   link: handshake unanswered: 500 hellos to 10.0.0.2:47800 in 5 s, no session (...)   (the
//         initiator's view of a down peer or a key mismatch, which only the peer sees as drops)
// Counts since the previous line of a kind are folded into the next one, never lost.
// DropReporter::poll returns these lines too, so every caller of the drop log (teleopd's chores)
// gets them without another hook.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "ipc/link/counters.hpp"
#include "ipc/link/datagram.hpp"
#include "rt/time.hpp"

namespace teleop::link {

class EventReporter {
public:
    // Hellos without a session for this long make one "handshake unanswered" line (and one per
    // such window after it).
    static constexpr rt::Nanos kNoAnswerWindow = 5 * rt::kSecond;

    explicit EventReporter(rt::Nanos period = rt::kSecond) : period_(period) {}
    std::vector<std::string> poll(const LinkCounters& c, rt::Nanos now);  // peer from c.peer

private:
    enum Kind { kLostTimeout, kLostGap, kReplaced, kSafeEntered, kSessionUp, kSafeLeft, kKinds };
    bool due(Kind k, std::uint64_t total, rt::Nanos now, std::uint64_t* since);

    rt::Nanos period_;
    std::array<std::uint64_t, kKinds> reported_{};
    std::array<rt::Nanos, kKinds> last_line_{};
    std::array<bool, kKinds> ever_{};
    bool was_lost_ = false;  // a loss was reported: the next session up is a resumption
    // hellos sent and sessions at the start of the current no-answer window
    std::uint64_t window_hellos_ = 0, window_sessions_ = 0;
    rt::Nanos window_start_ = -1;
};

}  // namespace teleop::link
