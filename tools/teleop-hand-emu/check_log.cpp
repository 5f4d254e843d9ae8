#include "tools/teleop-hand-emu/check_log.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>

#include "drivers/can/can_log.hpp"
#include "rt/time.hpp"

namespace teleop::hand_emu_tool {
namespace {

constexpr std::uint32_t kGetPositionGroup = 0x405, kGetStrainGroup = 0x40D;  // docs/can-schedule.md
constexpr std::uint8_t kSetPosition = 0xB0;                                  // SET P (48 | 0x80)
constexpr int kFirstPuck = 11;

bool is_request(const can::Frame& f) {
    return !f.is_extended() && f.dlc == 1 && (f.id == kGetPositionGroup || f.id == kGetStrainGroup);
}
int set_point_digit(const can::Frame& f) {  // 0..3, or -1
    if (f.is_extended() || f.dlc != 6 || f.data[0] != kSetPosition) return -1;
    const int to = static_cast<int>(f.id & 0x1F);
    return (f.id & 0x7E0) == 0 && to >= kFirstPuck && to < kFirstPuck + 4 ? to - kFirstPuck : -1;
}
int reply_digit(const can::Frame& f) {  // 0..3, or -1
    const int from = static_cast<int>((f.id >> 5) & 0x1F);
    return !f.is_extended() && (f.id & 0x400) && from >= kFirstPuck && from < kFirstPuck + 4 ? from - kFirstPuck : -1;
}

}  // namespace

int check_log(const std::string& path, double min_stream_s) {
    std::ifstream in(path);
    if (!in) {
        std::fprintf(stderr, "teleop-hand-emu: cannot read %s\n", path.c_str());
        return 2;
    }
    std::uint64_t lines = 0, frames = 0, bad = 0, requests = 0, error_frames = 0, get_p = 0, get_sg = 0;
    std::uint64_t set_points[4] = {}, replies[4] = {};
    rt::Nanos first = -1, last = 0, stream_first = -1, stream_last = 0, prev_request = -1, worst_gap = 0;
    std::string line, first_problem;
    while (std::getline(in, line)) {
        ++lines;
        can::LogEntry e;
        const can::ParseStatus st = can::parse_line(line.data(), line.size(), e);
        if (st == can::ParseStatus::kBlank) continue;
        if (st != can::ParseStatus::kOk) {
            if (bad++ == 0) first_problem = "line " + std::to_string(lines) + ": " + can::to_string(st) + ": " + line;
            continue;
        }
        ++frames;
        if (first < 0) first = e.t;
        last = e.t;
        if (e.f.is_error()) {
            ++error_frames;
            continue;
        }
        if (is_request(e.f)) {
            ++requests;
            ++(e.f.id == kGetPositionGroup ? get_p : get_sg);
            if (prev_request >= 0) worst_gap = std::max(worst_gap, e.t - prev_request);
            prev_request = e.t;
        }
        if (const int d = set_point_digit(e.f); d >= 0) {
            ++set_points[d];
            if (stream_first < 0) stream_first = e.t;
            stream_last = e.t;
        }
        if (const int d = reply_digit(e.f); d >= 0) ++replies[d];
    }
    const double span = frames ? 1e-9 * static_cast<double>(last - first) : 0.0;
    const double stream = stream_first >= 0 ? 1e-9 * static_cast<double>(stream_last - stream_first) : 0.0;
    auto rate = [&](std::uint64_t n) { return stream > 0 ? static_cast<double>(n) / stream : 0.0; };
    std::printf("%s: %llu lines, %llu frames over %.2f s, %llu unparsable, %llu error frames\n", path.c_str(),
                static_cast<unsigned long long>(lines), static_cast<unsigned long long>(frames), span,
                static_cast<unsigned long long>(bad), static_cast<unsigned long long>(error_frames));
    std::printf("streaming %.2f s: requests (GET P 0x405 + GET SG 0x40D) %.0f Hz, longest gap %.1f ms\n", stream,
                rate(requests), 1e-6 * static_cast<double>(worst_gap));
    std::printf("set-points F1 %.0f Hz, F2 %.0f Hz, F3 %.0f Hz, spread %.0f Hz; replies F1 %llu, F2 %llu, F3 %llu, spread %llu\n",
                rate(set_points[0]), rate(set_points[1]), rate(set_points[2]), rate(set_points[3]),
                static_cast<unsigned long long>(replies[0]), static_cast<unsigned long long>(replies[1]),
                static_cast<unsigned long long>(replies[2]), static_cast<unsigned long long>(replies[3]));
    int status = 0;
    if (bad) {
        std::printf("FAIL: %llu lines do not parse; first: %s\n", static_cast<unsigned long long>(bad), first_problem.c_str());
        status = 1;
    }
    if (stream < min_stream_s) {
        std::printf("FAIL: the hand streamed %.2f s, less than %.1f s\n", stream, min_stream_s);
        status = 1;
    }
    // The two-tick schedule, whatever the tick rate: GET P and GET SG alternate, and every digit
    // gets one set-point per two ticks (docs/can-schedule.md); 2 % slack for the ends of the log.
    auto near = [](double a, double b) { return std::abs(a - b) <= 0.02 * std::max(a, b) + 2; };
    std::printf("schedule: GET P %llu, GET SG %llu; set-points per digit per request %.3f %.3f %.3f %.3f (0.5 expected)\n",
                static_cast<unsigned long long>(get_p), static_cast<unsigned long long>(get_sg),
                requests ? static_cast<double>(set_points[0]) / static_cast<double>(requests) : 0.0,
                requests ? static_cast<double>(set_points[1]) / static_cast<double>(requests) : 0.0,
                requests ? static_cast<double>(set_points[2]) / static_cast<double>(requests) : 0.0,
                requests ? static_cast<double>(set_points[3]) / static_cast<double>(requests) : 0.0);
    if (!near(static_cast<double>(get_p), static_cast<double>(get_sg))) {
        std::printf("FAIL: GET P and GET SG do not alternate\n");
        status = 1;
    }
    for (int d = 0; d < 4; ++d)
        if (!near(2.0 * static_cast<double>(set_points[d]), static_cast<double>(requests))) {
            std::printf("FAIL: digit %d: %llu set-points for %llu requests, not one per two ticks\n", d,
                        static_cast<unsigned long long>(set_points[d]), static_cast<unsigned long long>(requests));
            status = 1;
        }
    for (int d = 0; d < 4; ++d)
        if (set_points[d] == 0 || replies[d] == 0) {
            std::printf("FAIL: digit %d has no set-points or no replies in the log\n", d);
            status = 1;
        }
    return status;
}

}  // namespace teleop::hand_emu_tool
