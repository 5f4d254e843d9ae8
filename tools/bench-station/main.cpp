// bench-station: does the operator station disturb teleopd's loops? One run of a teleopd pair on
// loopback (the scripted Exp. 2 operator squeezing), in alternating phases: without the station,
// then with teleop-station (its defaults: SCHED_BATCH, nice 10) and five WebSocket clients reading
// its frames, then the same with the station at --nice 0 (SCHED_BATCH only), kCycles times. The loops'
// wake-up latencies come from the boxes' own "loops" telemetry (10 Hz samples of every loop's
// last wake-up latency), teleopd's CPU from /proc. Prints `key: value` lines;
// station_loop_p99_ratio = p99 with / p99 without (issue 12 asks for <= 1.05).
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <memory>
#include <thread>

#include "tests/station/station_rig.hpp"

using namespace station_test;

namespace {

// Short phases, many cycles: on a shared machine the load of others changes over seconds, and
// alternating finely spreads it over the three conditions alike.
constexpr double kPhaseS = 4.0;
constexpr int kCycles = 8;
constexpr int kClients = 5;

double now_s() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// utime + stime of a process, in clock ticks.
long cpu_ticks(pid_t pid) {
    std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
    std::ostringstream text;
    text << in.rdbuf();
    const std::string s = text.str();
    const std::size_t close = s.rfind(')');
    if (close == std::string::npos) return 0;
    std::istringstream rest(s.substr(close + 2));
    std::string f;
    long ut = 0, st = 0;
    for (int i = 3; i <= 15 && rest >> f; ++i) {
        if (i == 14) ut = std::atol(f.c_str());
        if (i == 15) st = std::atol(f.c_str());
    }
    return ut + st;
}

struct LoopSamples {
    teleop::ipc::SegmentReader reader;
    teleop::ipc::ChannelCursor cursor;
    std::vector<const teleop::ipc::FieldSpec*> latency;
};

std::unique_ptr<LoopSamples> open_loops(const std::string& segment) {
    auto r = teleop::ipc::SegmentReader::open(segment);
    if (!r) return nullptr;
    auto ls = std::unique_ptr<LoopSamples>(new LoopSamples{std::move(r.value()), {}, {}});
    auto c = ls->reader.cursor("loops");
    if (!c) return nullptr;
    ls->cursor = c.value();
    for (const auto& f : ls->cursor.spec().fields)
        if (f.name.rfind("latency_us_", 0) == 0) ls->latency.push_back(&f);
    return ls;
}

void drain(LoopSamples& l, std::vector<double>& out) {
    std::vector<std::byte> buf(l.cursor.spec().effective_sample_bytes());
    while (l.cursor.next(buf.data()) == teleop::ipc::ChannelCursor::Poll::sample)
        for (const auto* f : l.latency) out.push_back(teleop::ipc::field_value(*f, buf.data()));
}

double quantile(std::vector<double> v, double q) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}
double p99(const std::vector<double>& v) { return quantile(v, 0.99); }

}  // namespace

int main(int argc, char** argv) {
    if (argc > 1) {
        std::printf("usage: bench-station   (no options; prints key: value lines)\n");
        return std::string(argv[1]) == "--help" || std::string(argv[1]) == "--version" ? 0 : 64;
    }
    Scratch s;
    const std::string tag = "bench" + std::to_string(getpid());
    // The rig alone first (the station's process is started and stopped per phase below).
    Rig rig = start_rig(s, tag, "operator = \"exp2\"\ntrials = 16", "objects = [\"plush-doll\", \"ocean-ball\", \"tennis-ball\", \"toy-egg\"]");
    if (rig.http_port < 0) return std::fprintf(stderr, "bench-station: %s\n", rig.why.c_str()), 1;
    const pid_t master_pid = children()[1], slave_pid = children()[0];
    Child first_station;
    first_station.pid = children()[2];
    teleop::tools::signal(first_station, SIGINT);
    teleop::tools::wait_for(first_station, 10);
    children().pop_back();
    if (!master_shows(rig.seg_m, [](auto v) { return v("link_up") == 1.0; })) return std::fprintf(stderr, "bench-station: no link\n"), 1;

    auto lm = open_loops(rig.seg_m), ls = open_loops(rig.seg_s);
    if (!lm || !ls) return std::fprintf(stderr, "bench-station: no loops channel\n"), 1;
    std::vector<double> lat[3];
    long cpu[3] = {0, 0, 0};
    for (int phase = 0; phase < 3 * kCycles; ++phase) {
        const int with = phase % 3;  // 0 without, 1 the station's defaults, 2 --nice 0
        Child station;
        std::vector<std::unique_ptr<Ws>> clients;
        std::atomic<bool> stop{false};
        std::thread reader;
        if (with) {
            std::string err;
            station = start(s, "station" + std::to_string(phase),
                            with == 1 ? std::vector<std::string>{sys_test::bin("teleop-station"), "--listen", "127.0.0.1:0", "--master", rig.seg_m, "--slave", rig.seg_s}
                                      : std::vector<std::string>{sys_test::bin("teleop-station"), "--listen", "127.0.0.1:0", "--master", rig.seg_m, "--slave", rig.seg_s, "--nice", "0"},
                            &err);
            const std::string log = "station" + std::to_string(phase) + ".log", marker = "listening on http://127.0.0.1:";
            teleop::test::wait_until([&] { return s.read(log).find(marker) != std::string::npos; }, 30);
            const std::string text = s.read(log);
            if (text.find(marker) == std::string::npos) return std::fprintf(stderr, "bench-station: station did not start\n%s", text.c_str()), 1;
            const int port = std::atoi(text.c_str() + text.find(marker) + marker.size());
            for (int i = 0; i < kClients; ++i) {
                clients.push_back(std::make_unique<Ws>());
                if (!clients.back()->open(port)) return std::fprintf(stderr, "bench-station: client %d: no handshake\n", i), 1;
            }
            reader = std::thread([&] {
                while (!stop.load())
                    for (auto& c : clients) c->next_text(0.05);
            });
        }
        drain(*lm, lat[with]), drain(*ls, lat[with]);  // what came before the phase is not the phase's
        lat[with].clear();
        const long c0 = cpu_ticks(master_pid) + cpu_ticks(slave_pid);
        const double end = now_s() + kPhaseS;
        std::vector<double> got;
        while (now_s() < end) {
            drain(*lm, got), drain(*ls, got);
            const timespec pause{0, 50'000'000};
            nanosleep(&pause, nullptr);
        }
        lat[with].insert(lat[with].end(), got.begin(), got.end());
        cpu[with] += cpu_ticks(master_pid) + cpu_ticks(slave_pid) - c0;
        if (with) {
            stop = true;
            reader.join();
            clients.clear();
            teleop::tools::signal(station, SIGINT);
            teleop::tools::wait_for(station, 10);
            children().pop_back();
        }
    }
    stop_all(nullptr);
    const double without = p99(lat[0]), with = p99(lat[1]), nice0 = p99(lat[2]);
    std::printf("station_loop_p99_us_without: %.1f\n", without);
    std::printf("station_loop_p99_us_with: %.1f\n", with);
    std::printf("station_loop_p99_us_with_nice0: %.1f\n", nice0);
    std::printf("station_loop_samples: %zu %zu %zu\n", lat[0].size(), lat[1].size(), lat[2].size());
    std::printf("station_teleopd_cpu_ratio: %.3f\n", cpu[0] > 0 ? static_cast<double>(cpu[1]) / static_cast<double>(cpu[0]) : 0.0);
    std::printf("station_loop_p99_ratio_nice0: %.3f\n", without > 0 ? nice0 / without : 0.0);
    // p99 rests on a handful of samples per condition; the median shows what the typical wake-up did
    const double m0 = quantile(lat[0], 0.5), m1 = quantile(lat[1], 0.5);
    std::printf("station_loop_p50_ratio: %.3f\n", m0 > 0 ? m1 / m0 : 0.0);
    std::printf("station_loop_p99_ratio: %.3f\n", without > 0 ? with / without : 0.0);
    return 0;
}
