// cyclictest's text output (rt-tests 2.x), written and read by one piece of code, so that our
// profiler prints what scripts made for cyclictest expect and one parser reads both programs.
// The layouts (from rt-tests' print_stat()/print_hist(), described in realtime-anchors.md §1.3-1.4):
//   summary   "T:%2d (%5d) P:%2d I:%ld C:%7lu Min:%7ld Act:%5ld Avg:%5ld Max:%8ld"
//   histogram "# Histogram", then per bin "%06d" and per thread " %06lu" / "\t%06lu", then
//             "# Total:" " %09llu"..., "# Min Latencies:" " %05lu"..., Avg, Max, Overflows the same,
//             "# Histogram Overflow at cycle number:", "# Thread N:" " %05lu"... [" # %05lu others"],
//             and a blank line.
// All values are µs; latencies are truncated to whole µs as cyclictest does. Our Avg is the mean
// of the ns samples truncated to µs; cyclictest averages already-truncated µs samples, so the two
// rules differ by less than 1 µs.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "rt/histogram.hpp"

namespace teleop::rt {

struct ThreadLatency {
    // the summary line
    int tid = 0;
    int priority = 0;
    long interval_us = 0;
    std::uint64_t cycles = 0;
    long min_us = 0, act_us = 0, avg_us = 0, max_us = 0;
    // the histogram block (bins empty: none)
    std::vector<std::uint64_t> bins;
    std::uint64_t total = 0;      // samples inside the bins
    std::uint64_t overflows = 0;
    std::vector<std::uint64_t> overflow_cycles;
    std::uint64_t overflow_others = 0;  // overflows not listed
};

// From a loop's latency histogram (1 µs bins) and its last wake-up latency.
ThreadLatency thread_latency(const Histogram& latency, Nanos last, int tid, int priority, Nanos interval);

std::string format_summary_line(int index, const ThreadLatency& t);  // no newline
std::string format_histogram(const std::vector<ThreadLatency>& threads);  // whole block, with "\n"s

struct LatencyOutput {
    std::vector<ThreadLatency> threads;
    bool has_summary = false;
    bool has_histogram = false;
};

// Reads -q output (summary lines, histogram block, or both; "# /dev/cpu_dma_latency ..." and
// "policy: ..." header lines are accepted and skipped). Every line must match the layout above
// byte for byte; the first one that does not is reported with its number. "" on success.
std::string parse_latency_output(std::string_view text, LatencyOutput& out);

}  // namespace teleop::rt
