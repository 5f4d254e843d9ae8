// The reader half of cyclictest_format.hpp: each line is parsed into numbers, formatted again
// with the writer's code, and must come out identical, which checks the layout byte for byte.
#include <cstdio>

#include "rt/cyclictest_format.hpp"

namespace teleop::rt {
namespace {

bool starts_with(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }

bool split_uints(std::string_view s, std::vector<std::uint64_t>& out) {
    out.clear();
    std::size_t i = 0;
    while (i < s.size()) {
        if (s[i] != ' ' && s[i] != '\t') return false;
        ++i;
        std::uint64_t v = 0;
        const std::size_t begin = i;
        while (i < s.size() && s[i] >= '0' && s[i] <= '9') v = v * 10 + static_cast<std::uint64_t>(s[i++] - '0');
        if (i == begin) return false;
        out.push_back(v);
    }
    return true;
}

struct Parser {
    explicit Parser(LatencyOutput& o) : out(o) {}
    LatencyOutput& out;
    std::size_t line_no = 0;
    enum class State { kFree, kBins, kStats, kOverflowLists } state = State::kFree;
    std::size_t next_bin = 0;
    std::size_t next_thread_list = 0;
    std::size_t summary_lines = 0;
    std::vector<std::uint64_t> v;

    std::string fail(std::string_view line, const char* why) const {
        return "line " + std::to_string(line_no) + " (\"" + std::string(line.substr(0, 80)) + "\"): " + why;
    }
    void ensure_threads(std::size_t n) {
        if (out.threads.size() < n) out.threads.resize(n);
    }

    std::string summary(std::string_view line) {
        ThreadLatency t;
        int index = 0, consumed = 0;
        unsigned long cycles = 0;
        const std::string s(line);
        if (std::sscanf(s.c_str(), "T:%d (%d) P:%d I:%ld C:%lu Min:%ld Act:%ld Avg:%ld Max:%ld%n", &index, &t.tid,
                        &t.priority, &t.interval_us, &cycles, &t.min_us, &t.act_us, &t.avg_us, &t.max_us,
                        &consumed) != 9 ||
            static_cast<std::size_t>(consumed) != s.size()) {
            return fail(line, "not a summary line T: ( ) P: I: C: Min: Act: Avg: Max:");
        }
        t.cycles = cycles;
        if (format_summary_line(index, t) != s) return fail(line, "summary line fields are not at cyclictest's widths");
        if (static_cast<std::size_t>(index) != summary_lines) return fail(line, "summary lines out of thread order");
        ++summary_lines;
        ensure_threads(summary_lines);
        ThreadLatency& d = out.threads[static_cast<std::size_t>(index)];
        d.tid = t.tid; d.priority = t.priority; d.interval_us = t.interval_us; d.cycles = t.cycles;
        d.min_us = t.min_us; d.act_us = t.act_us; d.avg_us = t.avg_us; d.max_us = t.max_us;
        out.has_summary = true;
        return "";
    }

    std::string bin(std::string_view line) {
        std::size_t i = 0;
        std::size_t index = 0;
        while (i < line.size() && line[i] >= '0' && line[i] <= '9') index = index * 10 + static_cast<std::size_t>(line[i++] - '0');
        if (i == 0 || !split_uints(line.substr(i), v) || v.empty()) return fail(line, "not a histogram bin line");
        if (index != next_bin) return fail(line, "histogram bins are not consecutive from 0");
        if (next_bin == 0) ensure_threads(v.size());
        if (v.size() != out.threads.size()) return fail(line, "histogram line has the wrong number of threads");
        for (std::size_t j = 0; j < v.size(); ++j) out.threads[j].bins.push_back(v[j]);
        ++next_bin;
        std::string canonical;
        char buf[32];
        std::snprintf(buf, sizeof buf, "%06d", static_cast<int>(index));
        canonical = buf;
        for (std::size_t j = 0; j < v.size(); ++j) {
            std::snprintf(buf, sizeof buf, j == 0 ? " %06lu" : "\t%06lu", static_cast<unsigned long>(v[j]));
            canonical += buf;
        }
        if (canonical != line) return fail(line, "histogram bin line is not \"%06d %06lu\\t%06lu...\"");
        return "";
    }

    std::string stats(std::string_view line, std::string_view tag, bool total) {
        if (!split_uints(line.substr(tag.size()), v) || v.size() != out.threads.size()) {
            return fail(line, "statistics line has the wrong number of thread columns");
        }
        std::string canonical(tag);
        char buf[32];
        for (std::uint64_t x : v) {
            if (total) std::snprintf(buf, sizeof buf, " %09llu", static_cast<unsigned long long>(x));
            else std::snprintf(buf, sizeof buf, " %05lu", static_cast<unsigned long>(x));
            canonical += buf;
        }
        if (canonical != line) return fail(line, total ? "expected \" %09llu\" columns" : "expected \" %05lu\" columns");
        return "";
    }

    std::string overflow_list(std::string_view line) {
        const std::string prefix = "# Thread " + std::to_string(next_thread_list) + ":";
        if (!starts_with(line, prefix) || next_thread_list >= out.threads.size()) {
            return fail(line, "expected the overflow list of the next thread");
        }
        ThreadLatency& t = out.threads[next_thread_list++];
        std::string_view rest = line.substr(prefix.size());
        const auto hash = rest.find(" # ");
        std::string_view list = rest.substr(0, hash);
        if (!split_uints(list, v)) return fail(line, "bad overflow cycle list");
        t.overflow_cycles = v;
        t.overflow_others = 0;
        if (hash != std::string_view::npos) {
            unsigned long others = 0;
            int consumed = 0;
            const std::string tail(rest.substr(hash));
            if (std::sscanf(tail.c_str(), " # %lu others%n", &others, &consumed) != 1 ||
                static_cast<std::size_t>(consumed) != tail.size()) {
                return fail(line, "bad \" # N others\" tail");
            }
            t.overflow_others = others;
        }
        std::string canonical = prefix;
        char buf[40];
        for (std::uint64_t c : t.overflow_cycles) {
            std::snprintf(buf, sizeof buf, " %05lu", static_cast<unsigned long>(c));
            canonical += buf;
        }
        if (t.overflow_others) {
            std::snprintf(buf, sizeof buf, " # %05lu others", static_cast<unsigned long>(t.overflow_others));
            canonical += buf;
        }
        if (canonical != line) return fail(line, "overflow list is not \" %05lu\"... [\" # %05lu others\"]");
        return "";
    }

    std::string line(std::string_view l) {
        ++line_no;
        if (state == State::kBins && !l.empty() && l[0] >= '0' && l[0] <= '9') return bin(l);
        if (state == State::kBins) state = State::kStats;
        if (state == State::kOverflowLists && starts_with(l, "# Thread ")) return overflow_list(l);
        if (l.empty()) {
            state = State::kFree;
            return "";
        }
        if (starts_with(l, "# /dev/cpu_dma_latency set to ") || starts_with(l, "policy: ")) return "";
        if (starts_with(l, "T:")) return summary(l);
        if (l == "# Histogram") {
            if (out.has_histogram) return fail(l, "second histogram block");
            out.has_histogram = true;
            state = State::kBins;
            return "";
        }
        if (state != State::kStats) return fail(l, "unexpected line");
        if (out.threads.empty()) return fail(l, "statistics before any histogram bin");
        struct Tag { const char* text; int field; };
        static constexpr Tag tags[] = {{"# Total:", 0}, {"# Min Latencies:", 1}, {"# Avg Latencies:", 2},
                                       {"# Max Latencies:", 3}, {"# Histogram Overflows:", 4}};
        for (const Tag& tag : tags) {
            if (!starts_with(l, tag.text)) continue;
            if (auto e = stats(l, tag.text, tag.field == 0); !e.empty()) return e;
            for (std::size_t j = 0; j < v.size(); ++j) {
                ThreadLatency& t = out.threads[j];
                const auto x = v[j];
                switch (tag.field) {
                    case 0: t.total = x; break;
                    case 1: t.min_us = static_cast<long>(x); break;
                    case 2: t.avg_us = static_cast<long>(x); break;
                    case 3: t.max_us = static_cast<long>(x); break;
                    default: t.overflows = x; break;
                }
            }
            return "";
        }
        if (l == "# Histogram Overflow at cycle number:") {
            state = State::kOverflowLists;
            return "";
        }
        return fail(l, "unknown statistics line");
    }
};

}  // namespace

std::string parse_latency_output(std::string_view text, LatencyOutput& out) {
    out = LatencyOutput{};
    Parser p(out);
    while (!text.empty()) {
        const auto nl = text.find('\n');
        const std::string_view l = text.substr(0, nl);
        if (auto e = p.line(l); !e.empty()) return e;
        if (nl == std::string_view::npos) break;
        text.remove_prefix(nl + 1);
    }
    if (!out.has_summary && !out.has_histogram) return "no summary line and no histogram in the output";
    if (p.state == Parser::State::kBins) return "histogram block ends without statistics";
    if (out.has_histogram && p.next_thread_list != out.threads.size()) return "histogram block has no overflow list for every thread";
    return "";
}

}  // namespace teleop::rt
