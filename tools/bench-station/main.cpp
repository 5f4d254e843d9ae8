// bench-station: does the operator station disturb teleopd's loops? One run of a teleopd pair on
// loopback (the scripted Exp. 2 operator squeezing), as deployed: the [rt] priorities of
// tools/deploy/{master,slave}.toml (SCHED_FIFO, mlockall; policy best_effort, since this machine
// is no PREEMPT_RT box: keys say what the loops got), and by default the deployed CPU layout scaled
// to the host (layout.hpp: the pinned loops on one CPU, everything else on the others). In
// alternating phases: without the station, with teleop-station (its defaults: SCHED_BATCH nice 10)
// and five clients on its operator page, then the same with the station at --nice 0, kCycles
// times. The clients: five WebSocket clients reading every frame, or (--chromium) five headless
// Chromium instances showing the page. Every wake-up of every loop comes from the boxes' "latency"
// channel (counts diffed at the phase's edges), teleopd's CPU from /proc. Prints `key: value`;
// station_loop_p99_ratio = p99 with / p99 without over the real-time loops (issue 12: <= 1.05).
#include <algorithm>
#include <array>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <map>
#include <thread>

#include <toml++/toml.h>

#include "rt/app/loop_names.hpp"
#include "tests/station/station_rig.hpp"
#include "tests/support/objects_file.hpp"
#include "tools/bench-station/clients.hpp"
#include "tools/bench-station/latency_feed.hpp"
#include "tools/bench-station/layout.hpp"
#include "tools/bench-station/procfs.hpp"

using namespace station_test;
using namespace bench_station;

namespace {

// Short phases, many cycles: on a shared machine the load of others changes over seconds, and
// alternating finely spreads it over the three conditions alike.
constexpr double kPhaseS = 4.0;  // --phase S
constexpr double kSettleS = 1.0;  // --chromium: after the stops and resumes (below)
constexpr int kCycles = 8;  // --cycles N for a quick look
const char* const kCondition[] = {"without", "with", "with_nice0"};

// The deployed box's [rt] table, kept but for what this machine cannot give (see the header):
// the pinned loops' CPU is the layout's (-1 in the shared layout), chores keeps -1 as deployed.
std::string deployed_rt(const char* role, const Layout& layout, std::string* why) {
    const std::string file = teleop::test::source_tree() + "/tools/deploy/" + role + ".toml";
    toml::table t;
    try {
        t = toml::parse_file(file);
    } catch (const toml::parse_error& e) {
        return *why = file + ": " + std::string(e.description()), "";
    }
    std::string out = "[rt]\npolicy = \"best_effort\"\nlock_memory = " +
                      std::string(t["rt"]["lock_memory"].value_or(true) ? "true" : "false") + "\n";
    for (const char* loop : {"io", "link", "estimator", "telemetry"}) {
        const int cpu = std::string(loop) == "telemetry" ? -1 : layout.loop_cpu();
        out += std::string(loop) + " = { priority = " + std::to_string(t["rt"][loop]["priority"].value_or(-1)) + ", cpu = " + std::to_string(cpu) + " }\n";
    }
    return out;
}

std::string box_toml(const char* role, int self, int peer, const std::string& seg, const std::string& emulation, const Layout& layout, std::string* why) {
    std::string t = sys_test::box_config(role, "127.0.0.1", self, "127.0.0.1", peer, seg, emulation);
    const std::size_t a = t.find("[rt]\n"), b = t.find("[telemetry]");
    const std::string rt = deployed_rt(role, layout, why);
    if (a == std::string::npos || b == std::string::npos || rt.empty()) return "";
    return t.replace(a, b - a, rt);
}

int fail(const std::string& why) { return std::fprintf(stderr, "bench-station: %s\n", why.c_str()), 1; }

struct Box {
    const char* role = "";
    const char* const* names = nullptr;
    std::size_t loops = 0;
    pid_t pid = -1;
    std::unique_ptr<LatencyFeed> feed;
    bool rt_loop(int i) const { return i < static_cast<int>(loops) && std::strcmp(names[i], teleop::app::kChoresLoop) != 0; }
    bool chores(int i) const { return i < static_cast<int>(loops) && !rt_loop(i); }
    // the loops with a CPU of their own in the [rt] table (not supervisor, not chores)
    bool pinned(int i) const { return rt_loop(i) && std::strcmp(names[i], teleop::app::kSupervisorLoop) != 0; }
};

// One line per figure, a column per condition.
void print_condition(const char* key, const Counts* c, int conditions) {
    auto line = [&](const char* what, int decimals, auto value) {
        std::printf("%s_%s:", key, what);
        for (int i = 0; i < conditions; ++i) std::printf(" %.*f", decimals, static_cast<double>(value(i)));
        std::printf("\n");
    };
    line("p50_us", 1, [&](int i) { return quantile_us(c[i], 0.5); });
    line("p99_us", 1, [&](int i) { return quantile_us(c[i], 0.99); });
    line("max_us", 0, [&](int i) { return max_us(c[i]); });
    line("wakeups", 0, [&](int i) { return total(c[i]); });
}

double ratio(double a, double b) { return b > 0 ? a / b : 0.0; }

}  // namespace

int main(int argc, char** argv) {
    bool chromium = false;
    int cycles = kCycles;
    double phase_s = kPhaseS;
    std::string asked_layout;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--chromium") { chromium = true; continue; }
        if (a == "--cycles" && i + 1 < argc && std::atoi(argv[i + 1]) > 0) { cycles = std::atoi(argv[++i]); continue; }
        if (a == "--phase" && i + 1 < argc && std::atof(argv[i + 1]) >= 1) { phase_s = std::atof(argv[++i]); continue; }
        if (a == "--layout" && i + 1 < argc && (std::string(argv[i + 1]) == "deployed" || std::string(argv[i + 1]) == "shared")) {
            asked_layout = argv[++i];
            continue;
        }
        std::printf("usage: bench-station [--layout deployed|shared] [--chromium] [--cycles N] [--phase S]   prints key: value lines\n"
                    "  --layout L   deployed: the loops on the highest (isolated, if any) CPU, teleopd's process, the\n"
                    "               station and the clients on the others (default with two CPUs or more); shared: no pinning\n"
                    "  --chromium   the five clients are headless Chromium instances on the operator page\n"
                    "               (Debian's chromium), not WebSocket clients\n"
                    "  --cycles N   N cycles of the three phases (default %d)\n"
                    "  --phase S    each phase S seconds (default %.0f)\n", kCycles, kPhaseS);
        return a == "--help" || a == "--version" ? 0 : 64;
    }
    std::string why;
    const Layout layout = Layout::choose(asked_layout, &why);
    if (!why.empty()) return fail(why);
    if (const std::string e = layout.apply(); !e.empty()) return fail(e);  // before anything starts: it all inherits
    std::vector<std::string> station_args;
    if (layout.deployed) station_args = {"--cpu", std::to_string(layout.housekeeping.front())};
    Scratch s;
    const std::string tag = "bench" + std::to_string(getpid());
    const std::string seg_m = "st-m-" + tag, seg_s = "st-s-" + tag;
    const std::vector<std::uint16_t> ports = teleop::test::free_udp_ports(2);
    if (ports.empty()) return std::fprintf(stderr, "bench-station: no free UDP ports\n"), 1;
    const int pm = ports[0], ps = ports[1];
    const std::string objects = "objects = [\"plush-doll\", \"ocean-ball\", \"tennis-ball\", \"toy-egg\"]";
    const std::string sc = box_toml("slave", ps, pm, seg_s, objects, layout, &why),
                      mc = box_toml("master", pm, ps, seg_m, "operator = \"exp2\"\ntrials = 16", layout, &why);
    if (sc.empty() || mc.empty()) return fail("no deployed [rt]: " + why);
    Box boxes[2];
    boxes[0].role = "master", boxes[0].names = teleop::app::kMasterLoops, boxes[0].loops = std::size(teleop::app::kMasterLoops);
    boxes[1].role = "slave", boxes[1].names = teleop::app::kSlaveLoops, boxes[1].loops = std::size(teleop::app::kSlaveLoops);
    for (Box* b : {&boxes[1], &boxes[0]}) {  // the slave first, as the rig starts
        const std::string role = b->role, seg = role == "master" ? seg_m : seg_s;
        Child c = start(s, role, {sys_test::bin("teleopd"), "--config", s.write(role + ".toml", role == "master" ? mc : sc), "--duration", "600"}, &why);
        if (c.pid < 0 || !teleop::tools::wait_for_segment(seg, 30, c)) return fail(role + " did not start: " + why + s.read(role + ".log"));
        b->pid = c.pid;
    }
    if (!master_shows(seg_m, [](auto v) { return v("link_up") == 1.0; })) return fail("no link");
    for (Box& b : boxes) {
        b.feed = LatencyFeed::open(b.pid == boxes[0].pid ? seg_m : seg_s);
        if (!b.feed) return fail(std::string(b.role) + ": no latency channel (a teleopd older than issue 12's?)");
        if (!teleop::test::wait_until([&] { return b.feed->poll(), b.feed->latest().t_ns >= 0; }, 10))
            return fail(std::string(b.role) + ": no complete latency publication in 10 s");
        // how the loops really run, from the kernel
        std::printf("station_loops_sched_%s: %s\n", b.role, loops_sched(b.pid).c_str());
        std::printf("station_memory_locked_%s: %s\n", b.role, memory_locked(b.pid).c_str());
        const std::string log = s.read(std::string(b.role) + ".log"), mark = "  running ";
        const std::size_t at = log.find(mark);
        std::printf("station_rt_plan_%s: %s\n", b.role, at == std::string::npos ? "as asked (no warning)"
                                                       : log.substr(at + mark.size(), log.find('\n', at) - at - mark.size()).c_str());
    }
    std::printf("station_layout: %s\n", layout.describe().c_str());
    for (const Box& b : boxes) std::printf("station_teleopd_cpus_%s: %s\n", b.role, cpus_allowed("/proc/" + std::to_string(b.pid)).c_str());
    std::printf("station_other_rt_threads: %d\n", other_rt_threads({boxes[0].pid, boxes[1].pid}));
    std::printf("station_clients: %d %s\nstation_phases: %d cycles x %d x %.0f s\nstation_load_start: %s\n", kClients,
                chromium ? "chromium" : "websocket", cycles, chromium ? 2 : 3, phase_s, load_average().c_str());

    std::map<std::string, std::array<Counts, 3>> by_loop;  // "master_falcon-io" -> per condition
    Counts rt[3], chores[3], alone[2], pinned[3];  // alone: the "without" phases of even and of odd cycles
    std::vector<std::array<Counts, 3>> cycle_rt(static_cast<std::size_t>(cycles));
    double cpu_s[3] = {0, 0, 0}, wall_s[3] = {0, 0, 0};
    // deployed: the loops' CPU per condition, in ticks: busy, of that the pinned loops', steal, all
    CpuTimes rt_cpu[3];
    double rt_cpu_loops[3] = {0, 0, 0};
    std::vector<std::string> pinned_names;
    for (const Box& b : boxes)
        for (int i = 0; i < static_cast<int>(b.loops); ++i)
            if (b.pinned(i)) pinned_names.emplace_back(b.names[i]);
    const auto loops_ticks = [&] { return threads_cpu_ticks(boxes[0].pid, pinned_names) + threads_cpu_ticks(boxes[1].pid, pinned_names); };
    std::uint64_t lost = 0;
    // With Chromium, both stations and their pages start once (a Chromium start costs seconds of
    // both CPUs, more than a phase) and a phase stops (SIGSTOP) the ones it is not about: "without"
    // is then station and browsers stopped. The WebSocket clients cost nothing to start: those
    // phases start and end their station, so "without" has none.
    StationRun resident[3];
    // with Chromium, the nice-10 station only: ten browsers' start-up alone took 85 s at load 16
    const int conditions = chromium ? 2 : 3;
    if (chromium)
        for (int c = 1; c < conditions; ++c)
            if (const std::string e = resident[c].start(s, "station-" + std::string(kCondition[c]), c == 2, seg_m, seg_s, true, station_args); !e.empty())
                return resident[1].stop(), resident[2].stop(), stop_all(nullptr), fail(e);
    for (int phase = 0; phase < conditions * cycles; ++phase) {
        const int with = phase % conditions;  // 0 without, 1 the station's defaults, 2 --nice 0
        StationRun fresh;
        if (chromium) {
            for (int c = 1; c < conditions; ++c) resident[c].pause(c != with);
            if (with && !resident[with].serving())
                return resident[1].stop(), resident[2].stop(), stop_all(nullptr), fail("a resumed station does not answer");
            // a resumed station and its pages first catch up on the frames they missed, which no
            // deployed browser does: a second to settle, in every phase alike, before measuring
            for (const double settle = now_s() + kSettleS; now_s() < settle;) {
                for (Box& b : boxes) b.feed->poll();
                const timespec pause{0, 50'000'000};
                nanosleep(&pause, nullptr);
            }
        } else if (with) {
            if (const std::string e = fresh.start(s, "station" + std::to_string(phase), with == 2, seg_m, seg_s, false, station_args); !e.empty())
                return fresh.stop(), stop_all(nullptr), fail(e);
        }
        Snapshot from[2];
        std::uint64_t lost0 = 0;
        for (int b = 0; b < 2; ++b) boxes[b].feed->poll(), from[b] = boxes[b].feed->latest(), lost0 += boxes[b].feed->lost();
        const double t0 = now_s();
        const double c0 = cpu_seconds(boxes[0].pid) + cpu_seconds(boxes[1].pid);
        const CpuTimes r0 = cpu_times(layout.rt_cpu);
        const double l0 = loops_ticks();
        while (now_s() < t0 + phase_s) {
            for (Box& b : boxes) b.feed->poll();
            const timespec pause{0, 50'000'000};
            nanosleep(&pause, nullptr);
        }
        cpu_s[with] += cpu_seconds(boxes[0].pid) + cpu_seconds(boxes[1].pid) - c0;
        wall_s[with] += now_s() - t0;
        const CpuTimes r1 = cpu_times(layout.rt_cpu);
        rt_cpu[with].busy += r1.busy - r0.busy, rt_cpu[with].steal += r1.steal - r0.steal, rt_cpu[with].all += r1.all - r0.all;
        rt_cpu_loops[with] += loops_ticks() - l0;
        if (phase == 1) {  // where the station's and its clients' threads may run (Chromium's children by now too)
            const StationRun& r = chromium ? resident[1] : fresh;
            std::vector<pid_t> roots{r.proc.pid};
            for (const Child& b : r.clients.browsers) roots.push_back(b.pid);
            std::printf("station_cpus_station_and_browsers: %s\nstation_cpus_bench_threads: %s\n", affinity_census(process_trees(roots)).c_str(),
                        affinity_census({getpid()}).c_str());
        }
        for (int b = 0; b < 2; ++b) {
            boxes[b].feed->poll();
            lost += boxes[b].feed->lost();
            const Snapshot& to = boxes[b].feed->latest();
            for (const auto& [i, counts] : to.loops) {
                if (boxes[b].rt_loop(i)) add_between(from[b], to, i, rt[with]), add_between(from[b], to, i, cycle_rt[static_cast<std::size_t>(phase / conditions)][with]);
                if (boxes[b].rt_loop(i) && with == 0) add_between(from[b], to, i, alone[(phase / conditions) % 2]);
                if (boxes[b].chores(i)) add_between(from[b], to, i, chores[with]);
                if (boxes[b].pinned(i)) add_between(from[b], to, i, pinned[with]);
                if (i < static_cast<int>(boxes[b].loops)) add_between(from[b], to, i, by_loop[std::string(boxes[b].role) + "_" + boxes[b].names[i]][with]);
            }
        }
        lost -= lost0;
        fresh.stop();
    }
    for (StationRun& r : resident) r.stop();
    stop_all(nullptr);
    double cpu_pct[3];
    for (int c = 0; c < 3; ++c) cpu_pct[c] = wall_s[c] > 0 ? 100.0 * cpu_s[c] / wall_s[c] : 0.0;
    std::printf("station_load_end: %s\n", load_average().c_str());
    std::printf("station_latency_records_lost_in_phases: %llu\n", static_cast<unsigned long long>(lost));
    std::printf("# a column per condition (%s): the real-time loops (every loop but chores, both boxes), then the chores loops\n",
                chromium ? "without, with" : "without, with, with_nice0");
    print_condition("station_loop", rt, conditions);
    std::printf("station_teleopd_cpu_pct:");
    for (int c = 0; c < conditions; ++c) std::printf(" %.2f", cpu_pct[c]);
    std::printf("\n");
    print_condition("station_chores", chores, conditions);
    if (layout.deployed) {  // who else ran on the loops' CPU: without isolcpus the scheduler balances any task onto it
        const auto pct = [&](const char* key, auto part) {
            std::printf("station_rt_cpu_%s_pct:", key);
            for (int c = 0; c < conditions; ++c) std::printf(" %.1f", rt_cpu[c].all > 0 ? 100.0 * part(c) / rt_cpu[c].all : 0.0);
            std::printf("\n");
        };
        pct("busy", [&](int c) { return rt_cpu[c].busy; });
        pct("pinned_loops", [&](int c) { return rt_cpu_loops[c]; });
        pct("others", [&](int c) { return std::max(0.0, rt_cpu[c].busy - rt_cpu_loops[c]); });
        pct("steal", [&](int c) { return rt_cpu[c].steal; });
    }
    for (const auto& [name, c] : by_loop) {  // which loops make the tail
        std::printf("station_p99_us_%s:", name.c_str());
        for (int i = 0; i < conditions; ++i) std::printf(" %.1f", quantile_us(c[static_cast<std::size_t>(i)], 0.99));
        std::printf("\n");
    }
    std::vector<double> per_cycle, per_cycle0;
    for (auto& c : cycle_rt) {
        per_cycle.push_back(ratio(quantile_us(c[1], 0.99), quantile_us(c[0], 0.99)));
        per_cycle0.push_back(ratio(quantile_us(c[2], 0.99), quantile_us(c[0], 0.99)));
    }
    std::printf("station_loop_p99_us_without_per_cycle:");  // how steady the no-station p99 is from phase to phase
    for (auto& c : cycle_rt) std::printf(" %.1f", quantile_us(c[0], 0.99));
    std::printf("\nstation_loop_p99_ratio_per_cycle:");
    for (double r : per_cycle) std::printf(" %.3f", r);
    std::printf("\nstation_loop_p99_ratio_cycle_median: %.3f\n", median(per_cycle));
    if (!chromium) {
        std::printf("station_loop_p99_ratio_nice0: %.3f\n", ratio(quantile_us(rt[2], 0.99), quantile_us(rt[0], 0.99)));
        std::printf("station_loop_p99_ratio_nice0_cycle_median: %.3f\n", median(per_cycle0));
    }
    // the same ratio with no station on either side: what the machine's own noise gives
    std::printf("station_loop_p99_ratio_without_odd_even: %.3f\n", ratio(quantile_us(alone[1], 0.99), quantile_us(alone[0], 0.99)));
    // io, link, estimator alone: in the deployed layout the loops on their own CPU (the supervisors share teleopd's)
    std::printf("station_loop_p99_ratio_pinned_loops: %.3f\n", ratio(quantile_us(pinned[1], 0.99), quantile_us(pinned[0], 0.99)));
    std::printf("station_loop_p50_ratio: %.3f\n", ratio(quantile_us(rt[1], 0.5), quantile_us(rt[0], 0.5)));
    std::printf("station_teleopd_cpu_ratio: %.3f\n", ratio(cpu_pct[1], cpu_pct[0]));
    std::printf("station_loop_p99_ratio: %.3f\n", ratio(quantile_us(rt[1], 0.99), quantile_us(rt[0], 0.99)));
    return 0;
}
