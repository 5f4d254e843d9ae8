#include "ipc/link/replay.hpp"

#include <algorithm>

namespace teleop::link {

ReplayWindow::ReplayWindow(std::uint32_t size) noexcept
    : size_(std::clamp<std::uint32_t>(size, 1, kMaxSize)) {}

void ReplayWindow::reset() noexcept {
    highest_ = 0;
    bits_.fill(0);
}

bool ReplayWindow::test(std::uint64_t seq) const noexcept {
    const std::uint64_t b = seq % kMaxSize;
    return (bits_[b / 64] >> (b % 64)) & 1u;
}

void ReplayWindow::set(std::uint64_t seq) noexcept {
    const std::uint64_t b = seq % kMaxSize;
    bits_[b / 64] |= std::uint64_t{1} << (b % 64);
}

void ReplayWindow::clear_range(std::uint64_t from, std::uint64_t to) noexcept {
    if (to - from >= kMaxSize) {
        bits_.fill(0);
        return;
    }
    // Counted, not `s <= to`: with to = 2^64 - 1 that condition never fails (found by
    // tests/fuzz/fuzz_replay_window, regression_seq_max_hang.bin).
    for (std::uint64_t k = 1; k <= to - from; ++k) {
        const std::uint64_t b = (from + k) % kMaxSize;
        bits_[b / 64] &= ~(std::uint64_t{1} << (b % 64));
    }
}

ReplayVerdict ReplayWindow::check(std::uint64_t seq) const noexcept {
    if (seq > highest_) return ReplayVerdict::kFresh;
    if (seq == 0 || highest_ - seq >= size_) return ReplayVerdict::kStale;
    return test(seq) ? ReplayVerdict::kReplayed : ReplayVerdict::kReordered;
}

ReplayVerdict ReplayWindow::accept(std::uint64_t seq) noexcept {
    const ReplayVerdict v = check(seq);
    if (v == ReplayVerdict::kFresh) {
        clear_range(highest_, seq);
        highest_ = seq;
        set(seq);
    } else if (v == ReplayVerdict::kReordered) {
        set(seq);
    }
    return v;
}

}  // namespace teleop::link
