// Replay protection by sequence number, per session. The window keeps the highest sequence number
// seen and one bit for each of the `size` numbers below it:
//   seq > highest                     fresh: the newest packet, the one the application applies
//   highest - size < seq <= highest,  bit clear: reordered but fresh (authentic, not yet seen;
//                                     counts as link activity, its payload is not applied because
//                                     something newer already was)
//   bit set                           replayed (a duplicate)
//   seq <= highest - size             stale (too old to tell a replay from a late packet)
#pragma once

#include <array>
#include <cstdint>

namespace teleop::link {

enum class ReplayVerdict : std::uint8_t { kFresh, kReordered, kReplayed, kStale };

class ReplayWindow {
public:
    static constexpr std::uint32_t kMaxSize = 1024;

    explicit ReplayWindow(std::uint32_t size = 64) noexcept;
    void reset() noexcept;  // a new session
    // Classifies seq without recording it (the caller verifies the tag first).
    ReplayVerdict check(std::uint64_t seq) const noexcept;
    // Records seq; returns the verdict check() gave.
    ReplayVerdict accept(std::uint64_t seq) noexcept;
    std::uint64_t highest() const noexcept { return highest_; }
    std::uint32_t size() const noexcept { return size_; }

private:
    bool test(std::uint64_t seq) const noexcept;
    void set(std::uint64_t seq) noexcept;
    void clear_range(std::uint64_t from, std::uint64_t to) noexcept;  // (from, to]

    std::uint32_t size_;
    std::uint64_t highest_ = 0;
    std::array<std::uint64_t, kMaxSize / 64> bits_{};  // bit (seq % kMaxSize)
};

}  // namespace teleop::link
