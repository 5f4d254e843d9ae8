#include "rt/latency_bins.hpp"

#include <algorithm>
#include <cmath>

#include "rt/histogram.hpp"

namespace teleop::rt {

double latency_quantile_us(std::span<const std::uint64_t> bins, std::uint64_t late, double q) {
    std::uint64_t total = late;
    for (std::uint64_t c : bins) total += c;
    if (total == 0) return 0;
    const std::size_t b = quantile_bin(bins, late, q);
    if (b >= bins.size()) return kLatencyLateUs;
    // the same rank quantile_bin reached, placed among the bin's own counts
    const auto rank = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(total))));
    std::uint64_t before = 0;
    for (std::size_t i = 0; i < b; ++i) before += bins[i];
    const double inside = (static_cast<double>(rank - before) - 0.5) / static_cast<double>(bins[b]);  // mid-count
    return latency_bin_lower_us(b) + inside * latency_bin_width_us(b);
}

}  // namespace teleop::rt
