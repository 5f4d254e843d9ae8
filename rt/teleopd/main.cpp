// teleopd: one box of the teleoperation rig (docs/teleopd.md). Start-up in this thread (config,
// real-time set-up, devices, telemetry), then the loops on the real-time runner, while this thread
// only waits for signals and does the non-real-time chores: drop-log lines, CAN log flushing,
// the "loops" telemetry channel.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <ctime>

#include "ipc/link/drop_log.hpp"
#include "ipc/telemetry_writer.hpp"
#include "rt/app/telemetry.hpp"
#include "rt/clocks.hpp"
#include "rt/periodic_runner.hpp"
#include "rt/process.hpp"
#include "rt/rate_supervisor.hpp"
#include "rt/teleopd/box.hpp"
#include "rt/teleopd/exit_codes.hpp"
#include "rt/teleopd/preflight.hpp"

using namespace teleop;
using teleopd::Exit;

namespace {

struct Args {
    std::string config, results;
    bool check = false;
    double duration_s = 0.0;
};

int usage(const char* why) {
    if (why) std::fprintf(stderr, "teleopd: %s\n", why);
    std::fprintf(stderr,
                 "usage: teleopd --config FILE [--duration S] [--results FILE]\n"
                 "       teleopd --check --config FILE\n"
                 "  --config FILE   the box's TOML configuration (docs/config.md)\n"
                 "  --check         pre-flight: validate the config, report the real-time environment and devices\n"
                 "  --duration S    stop after S seconds (default: until SIGINT/SIGTERM)\n"
                 "  --results FILE  master with emulation.operator = \"exp2\": one CSV row per trial at exit\n"
                 "signals: SIGINT/SIGTERM stop safely (zero force, fingers hold then idle); SIGUSR1 on the\n"
                 "master starts a pre-contact\n");
    return Exit::kUsage;
}

bool parse_args(int argc, char** argv, Args* a, const char** why) {
    for (int i = 1; i < argc; ++i) {
        const std::string s = argv[i];
        auto value = [&](const char* name) -> const char* {
            if (i + 1 >= argc) { *why = name; return nullptr; }
            return argv[++i];
        };
        if (s == "--config") { if (const char* v = value("--config needs a file")) a->config = v; else return false; }
        else if (s == "--results") { if (const char* v = value("--results needs a file")) a->results = v; else return false; }
        else if (s == "--duration") {
            const char* v = value("--duration needs seconds");
            if (!v) return false;
            char* end = nullptr;
            a->duration_s = std::strtod(v, &end);
            if (end == v || *end != '\0' || !(a->duration_s > 0)) { *why = "--duration needs a positive number of seconds"; return false; }
        } else if (s == "--check") a->check = true;
        else if (s == "--help" || s == "-h") { *why = nullptr; return false; }
        else { *why = "unknown option (see --help)"; return false; }
    }
    if (a->config.empty()) { *why = "--config FILE is required"; return false; }
    return true;
}

struct Trip final : rt::TripHandler {
    teleopd::Box* box = nullptr;
    std::atomic<bool> tripped{false};
    void on_trip(const rt::Trip&) noexcept override {
        box->trip();  // safe state first; main() reports which loop
        tripped.store(true, std::memory_order_relaxed);
    }
};

rt::RtPlan realtime_plan(const config::TeleopConfig& cfg) {
    rt::RtRequest req;
    req.priority = 1;
    for (int p : {cfg.rt.io.priority, cfg.rt.link.priority, cfg.rt.estimator.priority})
        req.priority = p > req.priority ? p : req.priority;
    req.lock_memory = cfg.rt.lock_memory;
    return rt::plan_realtime(rt::probe_environment(), req,
                             cfg.rt.policy == config::RtPolicy::kEnforce ? rt::RtPolicy::kEnforce : rt::RtPolicy::kBestEffort);
}

void publish_loops(teleopd::Box& box, const rt::PeriodicRunner& runner, rt::Nanos now) {
    app::LoopsSample s{};
    s.t_ns = now;
    for (std::size_t i = 0; i < runner.size() && i < 4; ++i) {
        const rt::LoopCounters& c = runner.counters(i);
        s.latency_last_us[i] = 1e-3 * static_cast<double>(c.last_latency.load(std::memory_order_relaxed));
        s.latency_max_us[i] = 1e-3 * static_cast<double>(c.max_latency.load(std::memory_order_relaxed));
        s.ticks[i] = c.ticks.load(std::memory_order_relaxed);
        s.overruns[i] = c.overruns.load(std::memory_order_relaxed);
    }
    box.loops_channel().write_as(s);
}

void print_loops(const rt::PeriodicRunner& runner) {
    for (std::size_t i = 0; i < runner.size(); ++i) {
        const rt::Histogram& lat = runner.latency(i);
        const rt::Histogram& ex = runner.exec_time(i);
        const rt::LoopCounters& c = runner.counters(i);
        std::printf("loop %-12s prio %2d: %8llu ticks, wake-up latency p50 %5.1f p99 %6.1f max %8.1f us, "
                    "exec p99 %6.1f us, overruns %llu\n",
                    runner.config(i).name.c_str(), runner.priority(i),
                    static_cast<unsigned long long>(c.ticks.load()), 1e-3 * static_cast<double>(lat.quantile(0.5)),
                    1e-3 * static_cast<double>(lat.quantile(0.99)), 1e-3 * static_cast<double>(lat.max()),
                    1e-3 * static_cast<double>(ex.quantile(0.99)), static_cast<unsigned long long>(c.overruns.load()));
    }
}

}  // namespace

int main(int argc, char** argv) {
    Args args;
    const char* why = nullptr;
    if (!parse_args(argc, argv, &args, &why)) return usage(why);

    config::TeleopConfig cfg;
    std::string error;
    if (!config::load_config(args.config, &cfg, &error)) {
        std::fprintf(stderr, "teleopd: %s\n", error.c_str());
        return Exit::kConfig;
    }
    if (args.check) return teleopd::preflight(cfg) == 0 ? Exit::kOk : Exit::kCheckFailed;

    const rt::RtPlan plan = realtime_plan(cfg);
    if (plan.refused) {
        std::fprintf(stderr, "teleopd: rt.policy = \"enforce\" and %s\n", plan.message.c_str());
        return Exit::kRealtime;
    }
    rt::RtProcess rt_process(plan);
    if (!rt_process.ok()) {
        std::fprintf(stderr, "teleopd: %s\n", rt_process.error().c_str());
        return Exit::kRealtime;
    }

    // Signals go to this thread only: block them before any loop thread exists.
    sigset_t sigs;
    sigemptyset(&sigs);
    for (int s : {SIGINT, SIGTERM, SIGUSR1}) sigaddset(&sigs, s);
    pthread_sigmask(SIG_BLOCK, &sigs, nullptr);

    int code = Exit::kOk;
    auto box = teleopd::Box::create(cfg, &error, &code);
    if (!box) {
        std::fprintf(stderr, "teleopd: %s\n", error.c_str());
        return code;
    }

    rt::PeriodicRunner runner(plan);
    int lowest = 99;
    for (const app::LoopSpec& l : box->loops()) {
        rt::LoopConfig lc;
        lc.name = l.name;
        lc.period = l.period;
        lc.priority = l.priority;
        lc.cpu = l.cpu;
        runner.add(*l.step, lc);
        lowest = l.priority < lowest ? l.priority : lowest;
    }
    Trip trip;
    trip.box = box.get();
    rt::RateSupervisor supervisor(rt::SupervisorConfig{}, trip);
    for (std::size_t i = 0; i < runner.size(); ++i)
        supervisor.watch(runner.config(i).name, runner.counters(i), runner.config(i).period);
    rt::LoopConfig sc;
    sc.name = "supervisor";
    sc.period = 10 * rt::kMillisecond;
    sc.priority = lowest > 1 ? lowest - 1 : 0;
    runner.add(supervisor, sc);

    if (const std::string e = runner.start(); !e.empty()) {
        std::fprintf(stderr, "teleopd: %s\n", e.c_str());
        return Exit::kRealtime;
    }
    std::printf("teleopd: %s running (%s), telemetry segment %s\n", config::to_string(cfg.role),
                plan.fifo ? "SCHED_FIFO" : "SCHED_OTHER",
                ipc::segment_path(cfg.telemetry_name).c_str());
    std::fflush(stdout);

    const rt::Nanos t0 = rt::monotonic_now();
    link::DropReporter drops;
    const timespec poll{0, 100'000'000};
    for (;;) {
        const int sig = sigtimedwait(&sigs, nullptr, &poll);
        const rt::Nanos now = rt::monotonic_now();
        if (sig == SIGINT || sig == SIGTERM) {
            std::printf("teleopd: %s, stopping safely\n", strsignal(sig));
            break;
        }
        if (sig == SIGUSR1) box->request_precontact();
        for (const std::string& l : drops.poll(box->link().counters(), now)) std::fprintf(stderr, "teleopd: %s\n", l.c_str());
        box->flush_logs();
        publish_loops(*box, runner, now);
        if (trip.tripped.load()) {
            const rt::Trip& t = supervisor.trip();
            std::fprintf(stderr, "teleopd: loop %s %s: safe state, stopping\n", t.loop_name,
                         t.reason == rt::TripReason::kStall ? "stalled" : "missed its deadlines repeatedly");
            code = Exit::kTripped;
            break;
        }
        if (box->device_fault()) {
            std::fprintf(stderr, "teleopd: device fault: safe state, stopping\n");
            code = Exit::kFault;
            break;
        }
        if (box->stop_requested()) {
            std::printf("teleopd: stop command, stopping safely\n");
            break;
        }
        if (box->script_done()) {
            std::printf("teleopd: the scripted operator finished\n");
            break;
        }
        if (args.duration_s > 0 && rt::to_seconds(now - t0) >= args.duration_s) break;
    }
    box->trip();  // the last ticks before the loops stop: zero force, hold
    const timespec settle{0, 50'000'000};
    nanosleep(&settle, nullptr);
    runner.stop();
    runner.join();
    box->shutdown(rt::monotonic_now());
    box->flush_logs();
    print_loops(runner);
    box->print_summary(stdout);
    if (!args.results.empty() && !box->write_results(args.results, &error)) {
        std::fprintf(stderr, "teleopd: %s\n", error.c_str());
        if (code == Exit::kOk) code = Exit::kFault;
    }
    return code;
}
