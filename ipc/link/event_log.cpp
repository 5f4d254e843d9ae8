#include "ipc/link/event_log.hpp"

namespace teleop::link {
namespace {

std::string times(std::uint64_t n) { return n > 1 ? " (" + std::to_string(n) + " times)" : ""; }

}  // namespace

bool EventReporter::due(Kind k, std::uint64_t total, rt::Nanos now, std::uint64_t* since) {
    if (total == reported_[k]) return false;
    if (ever_[k] && now - last_line_[k] < period_) return false;
    *since = total - reported_[k];
    reported_[k] = total;
    last_line_[k] = now;
    ever_[k] = true;
    return true;
}

std::vector<std::string> EventReporter::poll(const LinkCounters& c, rt::Nanos now) {
    const auto get = [](const std::atomic<std::uint64_t>& a) { return a.load(std::memory_order_relaxed); };
    const std::uint64_t p = get(c.peer);
    const PeerAddr peer{static_cast<std::uint32_t>(p >> 16), static_cast<std::uint16_t>(p & 0xFFFF)};
    const std::uint64_t gap = get(c.losses_gap), losses = get(c.losses), sessions = get(c.sessions);
    std::vector<std::string> lines;
    std::uint64_t n = 0;
    if (due(kLostTimeout, losses - gap, now, &n)) {
        lines.push_back("link: lost (timeout: no fresh packet from " + to_string(peer) + " within the loss window)" + times(n));
        was_lost_ = true;
    }
    if (due(kLostGap, gap, now, &n)) {
        lines.push_back("link: lost (gap: this box did not poll for longer than the loss window, stale packets discarded)" + times(n));
        was_lost_ = true;
    }
    if (due(kReplaced, get(c.replaced), now, &n))
        lines.push_back("link: session replaced by a proven new handshake from " + to_string(peer) + " (the peer restarted)" + times(n));
    if (due(kSafeEntered, get(c.safe_entered), now, &n))
        lines.push_back("link: safe state entered (slave holds its fingers, master force zero)" + times(n));
    if (due(kSessionUp, sessions, now, &n)) {
        lines.push_back(std::string("link: ") + (was_lost_ ? "resumed: " : "") + "session up (epoch " +
                        std::to_string(sessions) + ", peer " + to_string(peer) + ")" + times(n));
        was_lost_ = false;
    }
    if (due(kSafeLeft, get(c.safe_left), now, &n)) lines.push_back("link: safe state left (following again)" + times(n));
    const std::uint64_t hellos = get(c.hellos_sent);
    if (window_start_ < 0 || sessions != window_sessions_) {
        window_start_ = now;
        window_hellos_ = hellos;
        window_sessions_ = sessions;
    } else if (now - window_start_ >= kNoAnswerWindow) {
        if (hellos > window_hellos_)
            lines.push_back("link: handshake unanswered: " + std::to_string(hellos - window_hellos_) + " hellos to " +
                            to_string(peer) + " in " + std::to_string((now - window_start_) / rt::kSecond) +
                            " s, no session (is the peer running and reachable? a key mismatch shows on the peer as "
                            "'unauthenticated' drops: compare the key fingerprints both boxes print)");
        window_start_ = now;
        window_hellos_ = hellos;
    }
    return lines;
}

}  // namespace teleop::link
