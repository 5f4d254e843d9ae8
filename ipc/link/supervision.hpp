// Link supervision as libfranka does it: one verdict per control cycle. A cycle "succeeds" when
// at least one authentic, fresh data packet arrived in it; the command success rate is the share
// of successes over the last 100 cycles, and `lost_after` consecutive failures (libfranka: 20)
// declare the link lost. Round-trip times come from the peer's echo of our own send time.
#pragma once

#include <array>
#include <cstdint>

#include "rt/time.hpp"

namespace teleop::link {

// Round-trip statistics in a fixed histogram (10 µs bins up to 5 ms, one overflow bin), so the hot
// path only increments a counter.
class RttStats {
public:
    static constexpr int kBins = 500;
    static constexpr rt::Nanos kBinWidth = 10 * rt::kMicrosecond;

    void add(rt::Nanos rtt) noexcept;
    void reset() noexcept { *this = RttStats{}; }
    std::uint64_t count() const noexcept { return count_; }
    rt::Nanos last() const noexcept { return last_; }
    rt::Nanos min() const noexcept { return count_ ? min_ : 0; }
    rt::Nanos max() const noexcept { return max_; }
    rt::Nanos mean() const noexcept { return count_ ? sum_ / static_cast<rt::Nanos>(count_) : 0; }
    // Upper edge of the bin holding quantile q (0..1): resolution 10 µs. Overflow reports max().
    rt::Nanos quantile(double q) const noexcept;

private:
    std::uint64_t count_ = 0;
    rt::Nanos last_ = 0, min_ = 0, max_ = 0, sum_ = 0;
    std::array<std::uint32_t, kBins + 1> bins_{};
};

class Supervision {
public:
    static constexpr int kWindow = 100;

    explicit Supervision(std::uint32_t lost_after = 20) noexcept;
    // Start of a session: history cleared, counting starts from a full window of successes-to-be.
    void reset() noexcept;
    // One control cycle ended; `got_packet` says whether a fresh data packet arrived in it.
    void end_cycle(bool got_packet) noexcept;
    void on_sequence_gap(std::uint64_t missing) noexcept { seq_missing_ += missing; }
    void on_late_fill() noexcept { if (seq_missing_ > 0) --seq_missing_; }
    void on_rtt(rt::Nanos rtt) noexcept { rtt_.add(rtt); }

    bool lost() const noexcept { return consecutive_missing_ >= lost_after_; }
    std::uint32_t consecutive_missing() const noexcept { return consecutive_missing_; }
    std::uint32_t max_consecutive_missing() const noexcept { return max_consecutive_missing_; }
    std::uint32_t lost_after() const noexcept { return lost_after_; }
    // Share of the last min(cycles, 100) cycles that succeeded. A link never up has no rate:
    // rated() is false and success_rate() 0 (shown as "n/a"), never a reassuring 1.
    double success_rate() const noexcept;
    bool rated() const noexcept { return cycles_ > 0; }
    std::uint64_t cycles() const noexcept { return cycles_; }
    std::uint64_t missed_cycles() const noexcept { return missed_cycles_; }
    // Sequence numbers never received (gaps minus late fills) since the session began.
    std::uint64_t packets_missing() const noexcept { return seq_missing_; }
    const RttStats& rtt() const noexcept { return rtt_; }

private:
    std::uint32_t lost_after_;
    std::uint32_t consecutive_missing_ = 0, max_consecutive_missing_ = 0;
    std::uint64_t cycles_ = 0, missed_cycles_ = 0, seq_missing_ = 0;
    std::array<bool, kWindow> history_{};
    int head_ = 0, successes_ = 0;
    RttStats rtt_;
};

}  // namespace teleop::link
