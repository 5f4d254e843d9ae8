// What test_sys_teleopd_starve reads from a running pair of teleopd boxes: their control channels,
// every sample, by a reader thread that keeps each segment mapped (teleopd unlinks its segment at
// exit), and the loop summary lines each box prints at exit.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "ipc/telemetry_reader.hpp"

namespace sys_test {

// One channel's samples, the named fields only, in the order written.
struct Series {
    std::vector<std::string> names;
    std::vector<std::vector<double>> rows;
    std::uint64_t lost = 0;  // overwritten before the reader got to them
    std::size_t col(const char* n) const {
        for (std::size_t i = 0; i < names.size(); ++i)
            if (names[i] == n) return i;
        std::fprintf(stderr, "no field %s\n", n);
        std::abort();
    }
};

// Polls `segment`'s `channel` from its oldest sample until stop() (then drains it once more).
class ChannelWatch {
public:
    ChannelWatch(std::string segment, std::string channel, std::vector<std::string> fields)
        : segment_(std::move(segment)), channel_(std::move(channel)) {
        series_.names = std::move(fields);
        last_ = std::vector<std::atomic<double>>(series_.names.size());
        thread_ = std::thread([this] { run(); });
    }
    ~ChannelWatch() { stop(); }
    void stop() {
        stop_.store(true);
        if (thread_.joinable()) thread_.join();
    }
    // Valid after stop(); while running, only the counts below.
    const Series& series() const { return series_; }
    std::size_t samples() const { return count_.load(); }
    double last(const char* field) const { return last_[series_.col(field)].load(); }

private:
    void run() {
        std::optional<teleop::ipc::SegmentReader> reader;
        std::optional<teleop::ipc::ChannelCursor> cur;
        std::vector<const teleop::ipc::FieldSpec*> spec;
        std::vector<unsigned char> buf;
        for (bool final = false;;) {
            final = stop_.load();
            if (!cur) {
                auto r = teleop::ipc::SegmentReader::open(segment_);
                if (r) {
                    reader.emplace(std::move(r.value()));
                    auto c = reader->cursor(channel_, teleop::ipc::ChannelCursor::Start::oldest);
                    if (c) {
                        cur = c.value();
                        buf.resize(cur->spec().effective_sample_bytes());
                        for (const std::string& n : series_.names)
                            for (const teleop::ipc::FieldSpec& f : cur->spec().fields)
                                if (f.name == n) spec.push_back(&f);
                        if (spec.size() != series_.names.size()) std::abort();  // a field the channel lacks
                    }
                }
            }
            if (cur) {
                while (cur->next(buf.data()) == teleop::ipc::ChannelCursor::Poll::sample) {
                    std::vector<double> row(spec.size());
                    for (std::size_t i = 0; i < spec.size(); ++i) {
                        row[i] = teleop::ipc::field_value(*spec[i], buf.data());
                        last_[i].store(row[i]);
                    }
                    series_.rows.push_back(std::move(row));
                    count_.store(series_.rows.size());
                }
                series_.lost = cur->lost();
            }
            if (final) return;
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
    }

    std::string segment_, channel_;
    Series series_;
    std::vector<std::atomic<double>> last_;
    std::atomic<bool> stop_{false};
    std::atomic<std::size_t> count_{0};
    std::thread thread_;
};

// One loop's exit summary: "loop NAME prio P: T ticks, wake-up latency p50 A p99 B max C us,
// exec p99 E us, overruns O, longest gap G ms" (rt/teleopd/main.cpp print_loops).
struct LoopLine {
    std::string name;
    int prio = 0;
    unsigned long long ticks = 0, overruns = 0;
    double p50 = 0, p99 = 0, max = 0, exec_p99 = 0, gap_ms = 0;
};

inline std::vector<LoopLine> loop_lines(const std::string& log) {
    std::vector<LoopLine> out;
    for (std::size_t at = log.find("\nloop "); at != std::string::npos; at = log.find("\nloop ", at + 1)) {
        LoopLine l;
        char name[64] = {};
        if (std::sscanf(log.c_str() + at + 1,
                        "loop %63s prio %d: %llu ticks, wake-up latency p50 %lf p99 %lf max %lf us, exec p99 %lf us, "
                        "overruns %llu, longest gap %lf ms",
                        name, &l.prio, &l.ticks, &l.p50, &l.p99, &l.max, &l.exec_p99, &l.overruns, &l.gap_ms) == 9) {
            l.name = name;
            out.push_back(l);
        }
    }
    return out;
}

}  // namespace sys_test
