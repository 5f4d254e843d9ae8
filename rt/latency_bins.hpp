// Live wake-up latency counts of one loop, readable while the loop runs (the runner's Histogram is
// complete only after join()): every wake-up counted in one of kLatencyBins log-linear bins, so a
// reader that diffs two snapshots gets the distribution of every wake-up between them, not of
// occasional samples. teleopd publishes them in the "latency" telemetry channel (docs/teleopd.md);
// bench-station takes its per-phase p50/p99 from them.
//
// The bins: 1 µs wide below 32 µs (cyclictest's unit), then 32 per octave up to 8192 µs, so a bin
// is at most 1/32 of its lower edge wide (a ratio of two p99s is resolved to ~3 %, finer with the
// interpolation below); later wake-ups count as `late`. One writer (the loop's thread), relaxed
// atomics written by load + store: no lock, no read-modify-write, no allocation on the hot path.
#pragma once

#include <array>
#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>

#include "rt/time.hpp"

namespace teleop::rt {

inline constexpr std::size_t kLatencyPerOctave = 32;  // also the number of 1 µs bins below 32 µs
inline constexpr std::size_t kLatencyOctaves = 8;     // 32 µs .. 8192 µs
inline constexpr std::size_t kLatencyBins = kLatencyPerOctave * (1 + kLatencyOctaves);  // 288
inline constexpr double kLatencyLateUs = static_cast<double>(kLatencyPerOctave << kLatencyOctaves);  // 8192

// The bin of a wake-up `latency` ns late (negative: 0); kLatencyBins: late.
constexpr std::size_t latency_bin(Nanos latency) noexcept {
    const std::uint64_t us = latency > 0 ? static_cast<std::uint64_t>(latency / kMicrosecond) : 0;
    if (us < kLatencyPerOctave) return static_cast<std::size_t>(us);
    const auto octave = static_cast<std::size_t>(std::bit_width(us)) - static_cast<std::size_t>(std::bit_width(kLatencyPerOctave));  // 0: 32..63 µs
    if (octave >= kLatencyOctaves) return kLatencyBins;
    return kLatencyPerOctave * (1 + octave) + static_cast<std::size_t>((us >> octave) - kLatencyPerOctave);
}

// Bin b's lower edge and width in µs (b < kLatencyBins).
constexpr double latency_bin_lower_us(std::size_t b) noexcept {
    if (b < kLatencyPerOctave) return static_cast<double>(b);
    const std::size_t octave = b / kLatencyPerOctave - 1;
    return static_cast<double>((kLatencyPerOctave + b % kLatencyPerOctave) << octave);
}
constexpr double latency_bin_width_us(std::size_t b) noexcept {
    return b < kLatencyPerOctave ? 1.0 : static_cast<double>(std::size_t{1} << (b / kLatencyPerOctave - 1));
}

struct LatencyBins {
    std::array<std::atomic<std::uint64_t>, kLatencyBins> n{};
    std::atomic<std::uint64_t> late{0};

    // Writer side (the loop's thread only).
    void record(Nanos latency) noexcept {
        constexpr auto r = std::memory_order_relaxed;
        std::atomic<std::uint64_t>& c = latency_bin(latency) < kLatencyBins ? n[latency_bin(latency)] : late;
        c.store(c.load(r) + 1, r);
    }
};

// The q-quantile (0 < q <= 1) of counts `bins` (kLatencyBins of them) and `late`, in µs: the bin
// the shared rule picks (rt::quantile_bin, the rank counting the late ones), interpolated linearly
// inside it by the rank's place among the bin's counts; kLatencyLateUs when the rank is late, 0
// with no counts.
double latency_quantile_us(std::span<const std::uint64_t> bins, std::uint64_t late, double q);

}  // namespace teleop::rt
