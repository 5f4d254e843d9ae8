// Fixed-bin histogram for the loops' own statistics: wake-up latency in 1 µs bins (cyclictest's
// unit, so our figures and its figures mean the same thing) and step execution time in finer bins.
// Storage is sized once at construction; record() never allocates, so it may run on the hot path.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "rt/time.hpp"

namespace teleop::rt {

class Histogram {
public:
    // `bins` bins of `bin_width` each; a value v lands in bin floor(v / bin_width) (negative values
    // in bin 0), values at or past bins * bin_width count as overflows. Up to `overflow_records`
    // cycle numbers of overflowing samples are kept, as cyclictest keeps them.
    Histogram(Nanos bin_width, std::size_t bins, std::size_t overflow_records = 0);

    void record(Nanos value, std::uint64_t cycle) noexcept;
    void reset() noexcept;

    Nanos bin_width() const { return bin_width_; }
    std::span<const std::uint64_t> bins() const { return bins_; }
    std::uint64_t count() const { return count_; }  // every sample, overflows included
    std::uint64_t in_range() const { return count_ - overflows_; }
    std::uint64_t overflows() const { return overflows_; }
    // Cycle numbers of the first overflows (at most overflow_records of them).
    std::span<const std::uint64_t> overflow_cycles() const;

    Nanos min() const { return count_ ? min_ : 0; }
    Nanos max() const { return count_ ? max_ : 0; }
    Nanos sum() const { return sum_; }
    double mean() const;
    // Lower edge of the bin holding the q-quantile (0 < q <= 1); max() when it lies in the overflow.
    Nanos quantile(double q) const;

private:
    Nanos bin_width_;
    std::vector<std::uint64_t> bins_;
    std::vector<std::uint64_t> overflow_cycles_;
    std::size_t overflow_records_used_ = 0;
    std::uint64_t count_ = 0;
    std::uint64_t overflows_ = 0;
    Nanos min_ = 0;
    Nanos max_ = 0;
    Nanos sum_ = 0;
};

// The quantile rule shared by our histograms and parsed cyclictest histograms, so that both sides
// of a comparison are reduced the same way: the index of the first bin whose cumulative count
// reaches ceil(q * total), where total includes `overflows`; bins.size() if that rank lies in the
// overflow.
std::size_t quantile_bin(std::span<const std::uint64_t> bins, std::uint64_t overflows, double q);

}  // namespace teleop::rt
