// What the link counts. Written by the link thread only, read by telemetry and the drop reporter
// from other threads, hence relaxed atomics: lock-free, no system call, no ordering cost on x86.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace teleop::link {

// Order = order of the checks in Endpoint::handle (cheapest first: everything that needs no key,
// including the sequence window, before the tag; the tag before anything that trusts the payload).
enum class DropReason : std::uint8_t {
    kWrongPeer,        // source address is not the configured peer
    kMalformed,        // wrong length or magic, bad reserved bytes, out-of-range or non-finite field
    kWrongVersion,     // protocol version is not ours
    kWrongRole,        // sender claims our own role, or a handshake packet from the wrong side
    kNoSession,        // data for no session or another session (old, or before the handshake)
    kReplayed,         // duplicate sequence number in the window, or the hello of the live session
    kStale,            // sequence number outside the window (too old, or too far ahead), or an
                       // answer to an old handshake
    kUnauthenticated,  // tag does not verify under the key for that packet
    kCount
};
inline constexpr std::size_t kDropReasons = static_cast<std::size_t>(DropReason::kCount);

const char* to_string(DropReason r) noexcept;

struct LinkCounters {
    std::array<std::atomic<std::uint64_t>, kDropReasons> dropped{};
    // Source of the last packet dropped for each reason: (ip << 16) | port.
    std::array<std::atomic<std::uint64_t>, kDropReasons> last_source{};
    std::atomic<std::uint64_t> fresh{0};        // applied data packets
    std::atomic<std::uint64_t> late{0};         // authentic, reordered within the window, not applied
    std::atomic<std::uint64_t> sent{0};
    std::atomic<std::uint64_t> send_failed{0};  // socket full or peer unreachable
    std::atomic<std::uint64_t> recv_errors{0};
    std::atomic<std::uint64_t> hellos_sent{0};
    std::atomic<std::uint64_t> acks_sent{0};
    std::atomic<std::uint64_t> sessions{0};     // handshakes completed (the epoch)
    std::atomic<std::uint64_t> losses{0};       // sessions ended by the loss rule (either cause)
    std::atomic<std::uint64_t> losses_gap{0};   // ... of which: our own poll came too late (frozen box)
    std::atomic<std::uint64_t> replaced{0};     // live sessions ended by a handshake proven fresh
    std::atomic<std::uint64_t> hellos_answered{0};  // slave: hellos that opened a pending handshake
    std::atomic<std::uint64_t> mac_checks{0};   // tags computed on receive (the cost a flood causes)
    std::atomic<std::uint64_t> safe_entered{0}; // safety gate left kUp (hold / zero force)
    std::atomic<std::uint64_t> safe_left{0};    // safety gate entered kUp
    std::atomic<std::uint64_t> peer{0};         // the configured peer, (ip << 16) | port, for the log

    std::uint64_t drops(DropReason r) const noexcept {
        return dropped[static_cast<std::size_t>(r)].load(std::memory_order_relaxed);
    }
    std::uint64_t total_drops() const noexcept {
        std::uint64_t n = 0;
        for (const auto& d : dropped) n += d.load(std::memory_order_relaxed);
        return n;
    }
};

inline void bump(std::atomic<std::uint64_t>& c) noexcept {
    c.store(c.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);  // single writer
}

}  // namespace teleop::link
