#include "ipc/link/supervision.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::link {

void RttStats::add(rt::Nanos rtt) noexcept {
    if (rtt < 0) rtt = 0;
    if (count_ == 0 || rtt < min_) min_ = rtt;
    if (rtt > max_) max_ = rtt;
    last_ = rtt;
    sum_ += rtt;
    ++count_;
    const rt::Nanos bin = rtt / kBinWidth;
    ++bins_[static_cast<std::size_t>(std::min<rt::Nanos>(bin, kBins))];
}

rt::Nanos RttStats::quantile(double q) const noexcept {
    if (count_ == 0) return 0;
    q = std::clamp(q, 0.0, 1.0);
    const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
    std::uint64_t seen = 0;
    for (int b = 0; b < kBins; ++b) {
        seen += bins_[static_cast<std::size_t>(b)];
        if (seen >= std::max<std::uint64_t>(rank, 1)) return std::min((b + 1) * kBinWidth, max_);
    }
    return max_;
}

Supervision::Supervision(std::uint32_t lost_after) noexcept : lost_after_(std::max(lost_after, 1u)) {}

void Supervision::reset() noexcept {
    const std::uint32_t keep = lost_after_;
    *this = Supervision(keep);
}

void Supervision::end_cycle(bool got_packet) noexcept {
    ++cycles_;
    if (cycles_ > kWindow && history_[static_cast<std::size_t>(head_)]) --successes_;
    history_[static_cast<std::size_t>(head_)] = got_packet;
    if (got_packet) ++successes_;
    head_ = (head_ + 1) % kWindow;
    if (got_packet) {
        consecutive_missing_ = 0;
    } else {
        ++missed_cycles_;
        if (consecutive_missing_ < UINT32_MAX) ++consecutive_missing_;
        max_consecutive_missing_ = std::max(max_consecutive_missing_, consecutive_missing_);
    }
}

double Supervision::success_rate() const noexcept {
    if (cycles_ == 0) return 0.0;
    const auto n = std::min<std::uint64_t>(cycles_, kWindow);
    return static_cast<double>(successes_) / static_cast<double>(n);
}

}  // namespace teleop::link
