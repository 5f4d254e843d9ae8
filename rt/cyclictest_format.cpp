#include "rt/cyclictest_format.hpp"

#include <cinttypes>
#include <cstdlib>

namespace teleop::rt {
namespace {

using ul = unsigned long;

std::string printf_string(const char* tag, const std::vector<std::uint64_t>& values, bool total) {
    std::string s = tag;
    char buf[32];
    for (std::uint64_t v : values) {
        if (total) std::snprintf(buf, sizeof buf, " %09llu", static_cast<unsigned long long>(v));
        else std::snprintf(buf, sizeof buf, " %05lu", static_cast<ul>(v));
        s += buf;
    }
    return s;
}

std::string thread_overflow_line(std::size_t index, const ThreadLatency& t) {
    std::string s = "# Thread " + std::to_string(index) + ":";
    char buf[40];
    for (std::uint64_t c : t.overflow_cycles) {
        std::snprintf(buf, sizeof buf, " %05lu", static_cast<ul>(c));
        s += buf;
    }
    if (t.overflow_others > 0) {
        std::snprintf(buf, sizeof buf, " # %05lu others", static_cast<ul>(t.overflow_others));
        s += buf;
    }
    return s;
}

std::string bin_line(std::size_t bin, const std::vector<ThreadLatency>& threads) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%06d", static_cast<int>(bin));
    std::string s = buf;
    for (std::size_t j = 0; j < threads.size(); ++j) {
        std::snprintf(buf, sizeof buf, j == 0 ? " %06lu" : "\t%06lu", static_cast<ul>(threads[j].bins[bin]));
        s += buf;
    }
    return s;
}

}  // namespace

ThreadLatency thread_latency(const Histogram& h, Nanos last, int tid, int priority, Nanos interval) {
    auto us = [](Nanos v) { return static_cast<long>((v < 0 ? 0 : v) / kMicrosecond); };
    ThreadLatency t;
    t.tid = tid;
    t.priority = priority;
    t.interval_us = static_cast<long>(interval / kMicrosecond);
    t.cycles = h.count();
    t.min_us = us(h.min());
    t.max_us = us(h.max());
    t.act_us = us(last);
    t.avg_us = h.count() ? us(static_cast<Nanos>(h.mean())) : 0;
    t.bins.assign(h.bins().begin(), h.bins().end());
    t.total = h.in_range();
    t.overflows = h.overflows();
    t.overflow_cycles.assign(h.overflow_cycles().begin(), h.overflow_cycles().end());
    t.overflow_others = t.overflows - t.overflow_cycles.size();
    return t;
}

std::string format_summary_line(int index, const ThreadLatency& t) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "T:%2d (%5d) P:%2d I:%ld C:%7lu Min:%7ld Act:%5ld Avg:%5ld Max:%8ld", index,
                  t.tid, t.priority, t.interval_us, static_cast<ul>(t.cycles), t.min_us, t.act_us, t.avg_us,
                  t.max_us);
    return buf;
}

std::string format_histogram(const std::vector<ThreadLatency>& threads) {
    std::string s = "# Histogram\n";
    const std::size_t bins = threads.empty() ? 0 : threads[0].bins.size();
    for (std::size_t i = 0; i < bins; ++i) s += bin_line(i, threads) + "\n";
    std::vector<std::uint64_t> v;
    auto column = [&](auto field) {
        v.clear();
        for (const auto& t : threads) v.push_back(static_cast<std::uint64_t>(field(t)));
        return v;
    };
    using T = const ThreadLatency&;
    s += printf_string("# Total:", column([](T t) { return t.total; }), true) + "\n";
    s += printf_string("# Min Latencies:", column([](T t) { return t.min_us; }), false) + "\n";
    s += printf_string("# Avg Latencies:", column([](T t) { return t.avg_us; }), false) + "\n";
    s += printf_string("# Max Latencies:", column([](T t) { return t.max_us; }), false) + "\n";
    s += printf_string("# Histogram Overflows:", column([](T t) { return t.overflows; }), false) + "\n";
    s += "# Histogram Overflow at cycle number:\n";
    for (std::size_t j = 0; j < threads.size(); ++j) s += thread_overflow_line(j, threads[j]) + "\n";
    s += "\n";
    return s;
}

}  // namespace teleop::rt
