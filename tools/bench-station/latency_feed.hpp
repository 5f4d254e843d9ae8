// One box's "latency" telemetry channel (docs/teleopd.md) read as snapshots: each chores tick
// publishes every loop's cumulative wake-up counts in slices of app::kLatencySlice bins, all under
// the tick's t_ns, before the next tick's. So the first record of a new t_ns completes the
// previous publication, which becomes latest(); a publication the reader joined halfway is never
// used. Diffing two snapshots gives every wake-up between their t_ns, per loop.
#pragma once

#include <algorithm>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ipc/telemetry_reader.hpp"
#include "rt/app/telemetry.hpp"
#include "rt/latency_bins.hpp"

namespace bench_station {

using teleop::rt::kLatencyBins;

inline constexpr int kSlices = static_cast<int>(kLatencyBins / teleop::app::kLatencySlice);  // per loop and publication

// Counts per bin, kLatencyBins of them then the late ones.
using Counts = std::vector<std::uint64_t>;

struct Snapshot {
    std::int64_t t_ns = -1;            // -1: none yet
    std::map<int, Counts> loops;       // loop index -> its counts
    std::map<int, int> slices;         // loop index -> slices seen (complete: all of them)
};

class LatencyFeed {
public:
    static std::unique_ptr<LatencyFeed> open(const std::string& segment) {
        auto r = teleop::ipc::SegmentReader::open(segment);
        if (!r) return nullptr;
        std::unique_ptr<LatencyFeed> f(new LatencyFeed(std::move(r.value())));
        auto c = f->reader_.cursor("latency");
        if (!c) return nullptr;
        f->cursor_ = c.value();
        return f;
    }

    // Takes every record written since the last call.
    void poll() {
        teleop::app::LatencySample s{};
        while (cursor_.next(&s) == teleop::ipc::ChannelCursor::Poll::sample) {
            if (s.t_ns != pending_.t_ns) {
                if (complete(pending_)) latest_ = pending_;
                pending_ = Snapshot{};
                pending_.t_ns = s.t_ns;
            }
            Counts& c = pending_.loops[s.loop];
            if (c.empty()) c.assign(kLatencyBins + 1, 0);
            for (std::size_t j = 0; j < teleop::app::kLatencySlice && s.first_bin + j < kLatencyBins; ++j) c[s.first_bin + j] = s.n[j];
            c[kLatencyBins] = s.late;
            ++pending_.slices[s.loop];
        }
    }
    const Snapshot& latest() const { return latest_; }
    std::uint64_t lost() const { return cursor_.lost(); }

private:
    explicit LatencyFeed(teleop::ipc::SegmentReader r) : reader_(std::move(r)) {}
    static bool complete(const Snapshot& s) {
        return s.t_ns >= 0 && !s.slices.empty() &&
               std::all_of(s.slices.begin(), s.slices.end(), [](const auto& kv) { return kv.second == kSlices; });
    }

    teleop::ipc::SegmentReader reader_;
    teleop::ipc::ChannelCursor cursor_;
    Snapshot pending_, latest_;
};

// Adds to `into` loop `loop`'s wake-ups from snapshot a to b (a loop absent from either: none).
inline void add_between(const Snapshot& a, const Snapshot& b, int loop, Counts& into) {
    if (into.empty()) into.assign(kLatencyBins + 1, 0);
    const auto x = a.loops.find(loop), y = b.loops.find(loop);
    if (x == a.loops.end() || y == b.loops.end()) return;
    for (std::size_t i = 0; i <= kLatencyBins; ++i) into[i] += y->second[i] - x->second[i];
}

inline std::uint64_t total(const Counts& c) {
    std::uint64_t n = 0;
    for (std::uint64_t v : c) n += v;
    return n;
}

// The q-quantile in µs by the shared rule (rt::latency_quantile_us).
inline double quantile_us(const Counts& c, double q) {
    if (c.empty()) return 0;
    return teleop::rt::latency_quantile_us(std::span<const std::uint64_t>(c.data(), kLatencyBins), c[kLatencyBins], q);
}

// The largest wake-up, to its bin: the upper edge of the highest bin with a count (kLatencyLateUs
// when some were late: at least that).
inline double max_us(const Counts& c) {
    if (c.empty()) return 0;
    if (c[kLatencyBins] > 0) return teleop::rt::kLatencyLateUs;
    for (std::size_t b = kLatencyBins; b-- > 0;)
        if (c[b] > 0) return teleop::rt::latency_bin_lower_us(b) + teleop::rt::latency_bin_width_us(b);
    return 0;
}

}  // namespace bench_station
