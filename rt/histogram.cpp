#include "rt/histogram.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::rt {

Histogram::Histogram(Nanos bin_width, std::size_t bins, std::size_t overflow_records)
    : bin_width_(bin_width > 0 ? bin_width : 1), bins_(bins, 0), overflow_cycles_(overflow_records, 0) {}

void Histogram::record(Nanos value, std::uint64_t cycle) noexcept {
    if (count_ == 0 || value < min_) min_ = value;
    if (count_ == 0 || value > max_) max_ = value;
    ++count_;
    sum_ += value;
    const Nanos index = value < 0 ? 0 : value / bin_width_;
    if (static_cast<std::uint64_t>(index) < bins_.size()) {
        ++bins_[static_cast<std::size_t>(index)];
        return;
    }
    ++overflows_;
    if (overflow_records_used_ < overflow_cycles_.size()) overflow_cycles_[overflow_records_used_++] = cycle;
}

void Histogram::reset() noexcept {
    std::fill(bins_.begin(), bins_.end(), 0);
    overflow_records_used_ = 0;
    count_ = overflows_ = 0;
    min_ = max_ = sum_ = 0;
}

std::span<const std::uint64_t> Histogram::overflow_cycles() const {
    return std::span<const std::uint64_t>(overflow_cycles_.data(), overflow_records_used_);
}

double Histogram::mean() const {
    return count_ ? static_cast<double>(sum_) / static_cast<double>(count_) : 0.0;
}

Nanos Histogram::quantile(double q) const {
    if (count_ == 0) return 0;
    const std::size_t bin = quantile_bin(bins_, overflows_, q);
    if (bin >= bins_.size()) return max_;
    return static_cast<Nanos>(bin) * bin_width_;
}

std::size_t quantile_bin(std::span<const std::uint64_t> bins, std::uint64_t overflows, double q) {
    std::uint64_t total = overflows;
    for (std::uint64_t c : bins) total += c;
    if (total == 0) return 0;
    q = std::clamp(q, 0.0, 1.0);
    auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(total)));
    if (rank == 0) rank = 1;
    std::uint64_t cumulative = 0;
    for (std::size_t i = 0; i < bins.size(); ++i) {
        cumulative += bins[i];
        if (cumulative >= rank) return i;
    }
    return bins.size();
}

}  // namespace teleop::rt
