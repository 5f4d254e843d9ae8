// teleopd: one box of the teleoperation rig (docs/teleopd.md). Start-up in this thread (config,
// real-time set-up, devices, telemetry), then the loops on the real-time runner, the non-real-time
// chores among them (rt/teleopd/chores.hpp), while this thread only waits for the stop they
// decide, then stops the loops safely and prints the summary.
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include "ipc/link/auth.hpp"
#include "ipc/telemetry_writer.hpp"
#include "rt/app/loop_names.hpp"
#include "rt/instance_lock.hpp"
#include "rt/periodic_runner.hpp"
#include "rt/process.hpp"
#include "rt/rate_supervisor.hpp"
#include "rt/teleopd/box.hpp"
#include "rt/teleopd/can_log_session.hpp"
#include "rt/teleopd/chores.hpp"
#include "rt/teleopd/exit_codes.hpp"
#include "rt/teleopd/preflight.hpp"
#include "rt/version.hpp"

using namespace teleop;
using teleopd::Exit;

namespace {

// Until the chores loop takes SIGINT/SIGTERM with sigtimedwait, a handler notes them: start-up
// then ends early and safely instead of dying with the devices half set up. No SA_RESTART, so a
// start-up call that blocks returns EINTR.
volatile sig_atomic_t g_stop_signal = 0;
void on_start_signal(int sig) {
    if (sig != SIGUSR1) g_stop_signal = sig;  // a pre-contact request before the loops run: dropped
}
void install_signal_handling() {
    struct sigaction sa {};
    sa.sa_handler = on_start_signal;
    sigemptyset(&sa.sa_mask);
    for (int s : {SIGINT, SIGTERM, SIGUSR1}) sigaction(s, &sa, nullptr);
    ipc::Segment::install_truncation_guard();  // `truncate -s 0` of our segment: stop safely, not SIGBUS
}

struct Args {
    std::string config, results;
    bool check = false;
    bool as_unit = false;
    double duration_s = 0.0;
};

// --help (why == nullptr): to stdout, exit 0; a mistake: to stderr, exit 64.
int usage(const char* why) {
    if (why) std::fprintf(stderr, "teleopd: %s\n", why);
    std::fprintf(why ? stderr : stdout,
                 "usage: teleopd --config FILE [--duration S] [--results FILE]\n"
                 "       teleopd --check [--as-unit] --config FILE\n"
                 "  --config FILE   the box's TOML configuration (docs/config.md)\n"
                 "  --check         pre-flight: validate the config, report the real-time environment and devices\n"
                 "  --as-unit       with --check: as the installed unit runs it (its user, limits, capabilities)\n"
                 "  --duration S    stop after S seconds (default: until SIGINT/SIGTERM)\n"
                 "  --results FILE  master with emulation.operator = \"exp2\": one CSV row per trial at exit\n"
                 "signals: SIGINT/SIGTERM stop safely (zero force, fingers hold then idle); SIGUSR1 on the\n"
                 "master starts a pre-contact\n"
                 "       teleopd --help | --version\n");
    return why ? Exit::kUsage : Exit::kOk;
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
        else if (s == "--as-unit") a->as_unit = true;
        else if (s == "--help" || s == "-h") { *why = nullptr; return false; }
        else { *why = "unknown option (see --help)"; return false; }
    }
    if (a->config.empty()) { *why = "--config FILE is required"; return false; }
    if (a->as_unit && !a->check) { *why = "--as-unit goes with --check"; return false; }
    return true;
}

// --results is written at exit; find an unusable path now, not after the run. Creates nothing.
std::string results_problem(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0) {
        if (!S_ISREG(st.st_mode)) return "--results " + path + ": not a regular file";
        const int fd = ::open(path.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
        if (fd < 0) return "--results " + path + ": cannot write: " + std::strerror(errno);
        ::close(fd);
        return "";
    }
    if (errno != ENOENT) return "--results " + path + ": " + std::strerror(errno);
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) return "--results " + path + ": cannot create: " + std::strerror(errno);
    ::close(fd);
    ::unlink(path.c_str());
    return "";
}

// One spelling per file for its lock: the real path of its directory, then its name.
std::string canonical_file(const std::string& path) {
    const std::size_t slash = path.rfind('/');
    const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
    char* real = ::realpath(dir.c_str(), nullptr);
    if (real == nullptr) return path;  // the log's own open will say what is wrong with it
    const std::string out = std::string(real) + "/" + path.substr(slash == std::string::npos ? 0 : slash + 1);
    std::free(real);
    return out;
}

// What this box must own alone (rt/instance_lock.hpp): its real devices, its CAN log, its
// telemetry name. Emulated devices live in the process and need no lock.
std::vector<rt::LockClaim> instance_claims(const config::TeleopConfig& cfg) {
    std::vector<rt::LockClaim> c;
    if (cfg.role == config::Role::kSlave && !cfg.hand.emulated)
        c.push_back({"can-" + cfg.hand.can_interface, "the hand's CAN interface " + cfg.hand.can_interface});
    if (cfg.role == config::Role::kMaster && !cfg.falcon.emulated) {
        const std::string n = std::to_string(cfg.falcon.usb_index);
        c.push_back({"falcon-usb" + n, "the Falcon usb:" + n});
    }
    if (cfg.role == config::Role::kSlave && !cfg.can_log_file.empty())
        c.push_back({"canlog-" + canonical_file(cfg.can_log_file), "the CAN log " + cfg.can_log_file});
    const std::string tm = teleopd::telemetry_name(cfg);
    c.push_back({"telemetry-" + tm, "the telemetry segment " + ipc::segment_path(tm)});
    return c;
}

struct Trip final : rt::TripHandler {
    teleopd::Box* box = nullptr;
    std::atomic<bool> tripped{false};
    void on_trip(const rt::Trip&) noexcept override {
        box->trip();  // safe state first; main() reports which loop
        tripped.store(true, std::memory_order_release);  // the chores loop then reads the trip
    }
};

// The box started, so its key loaded: the same file again, for the start-up line only.
std::string key_fingerprint(const config::TeleopConfig& cfg) {
    link::Key key;
    std::string error;
    return link::load_key_file(cfg.link.key_file, &key, &error) ? link::key_fingerprint(key) : "unknown (" + error + ")";
}

rt::RtPlan realtime_plan(const config::TeleopConfig& cfg) {
    rt::RtRequest req;
    req.priority = 1;
    for (int p : {cfg.rt.io.priority, cfg.rt.link.priority, cfg.rt.estimator.priority, cfg.rt.telemetry.priority})
        req.priority = p > req.priority ? p : req.priority;
    req.lock_memory = cfg.rt.lock_memory;
    return rt::plan_realtime(rt::probe_environment(), req,
                             cfg.rt.policy == config::RtPolicy::kEnforce ? rt::RtPolicy::kEnforce : rt::RtPolicy::kBestEffort);
}

// Why the box stops, in one line, and its exit code.
int report_stop(teleopd::Stop why, const teleopd::Chores& chores, const rt::RateSupervisor& supervisor,
                const config::TeleopConfig& cfg) {
    using teleopd::Stop;
    switch (why) {
    case Stop::kSignal:
        std::printf("teleopd: %s, stopping safely\n", strsignal(chores.signal()));
        return Exit::kOk;
    case Stop::kTrip: {
        const rt::Trip& t = supervisor.trip();
        if (t.reason == rt::TripReason::kStall)
            std::fprintf(stderr, "teleopd: loop %s stalled for %.0f ms (rt.stall_trip_ms = %u): safe state, stopping\n",
                         t.loop_name, 1e-6 * static_cast<double>(t.value), cfg.rt.stall_trip_ms);
        else
            std::fprintf(stderr, "teleopd: loop %s missed %llu deadlines in a row: safe state, stopping\n", t.loop_name,
                         static_cast<unsigned long long>(t.value));
        return Exit::kTripped;
    }
    case Stop::kTruncated:
        std::fprintf(stderr, "teleopd: telemetry segment %s was truncated by another process: safe state, stopping\n",
                     ipc::segment_path(teleopd::telemetry_name(cfg)).c_str());
        return Exit::kTelemetry;
    case Stop::kFault:
        std::fprintf(stderr, "teleopd: device fault: safe state, stopping\n");
        return Exit::kFault;
    case Stop::kCommand:
        std::printf("teleopd: stop command, stopping safely\n");
        return Exit::kOk;
    case Stop::kScript:
        std::printf("teleopd: the scripted operator finished\n");
        return Exit::kOk;
    case Stop::kDuration:
    case Stop::kNone:
        break;
    }
    return Exit::kOk;
}

void print_loops(const rt::PeriodicRunner& runner) {
    for (std::size_t i = 0; i < runner.size(); ++i) {
        const rt::Histogram& lat = runner.latency(i);
        const rt::Histogram& ex = runner.exec_time(i);
        const rt::LoopCounters& c = runner.counters(i);
        std::printf("loop %-12s prio %2d: %8llu ticks, wake-up latency p50 %5.1f p99 %6.1f max %8.1f us, "
                    "exec p99 %6.1f us, overruns %llu, longest gap %.1f ms\n",
                    runner.config(i).name.c_str(), runner.priority(i),
                    static_cast<unsigned long long>(c.ticks.load()), 1e-3 * static_cast<double>(lat.quantile(0.5)),
                    1e-3 * static_cast<double>(lat.quantile(0.99)), 1e-3 * static_cast<double>(lat.max()),
                    1e-3 * static_cast<double>(ex.quantile(0.99)), static_cast<unsigned long long>(c.overruns.load()),
                    1e-6 * static_cast<double>(c.longest_gap.load()));
    }
}

}  // namespace

int main(int argc, char** argv) {
    if (answered_version(argc, argv, "teleopd")) return Exit::kOk;
    install_signal_handling();
    Args args;
    const char* why = nullptr;
    if (!parse_args(argc, argv, &args, &why)) return usage(why);
    if (!args.results.empty()) {
        if (const std::string e = results_problem(args.results); !e.empty()) {
            std::fprintf(stderr, "teleopd: %s\n", e.c_str());
            return Exit::kUsage;
        }
    }

    config::TeleopConfig cfg;
    std::string error;
    if (!config::load_config(args.config, &cfg, &error)) {
        std::fprintf(stderr, "teleopd: %s\n", error.c_str());
        return Exit::kConfig;
    }
    if (args.check) return teleopd::preflight(cfg, args.as_unit) == 0 ? Exit::kOk : Exit::kCheckFailed;

    // Before anything touches a device, the log or the segment: a second instance stops here.
    pid_t holder = -1;
    const auto lock = rt::InstanceLock::acquire(rt::InstanceLock::default_dir(), instance_claims(cfg), &error, &holder);
    if (!lock) {
        std::fprintf(stderr, "teleopd: %s\n", error.c_str());
        return holder >= 0 ? Exit::kInUse : Exit::kConfig;
    }

    if (cfg.role == config::Role::kSlave && !cfg.can_log_file.empty() && cfg.can_log_sessions > 0) {
        std::string removed;
        const unsigned long number = teleopd::next_session_number(cfg.can_log_file);
        const int n = teleopd::prune_session_logs(cfg.can_log_file, cfg.can_log_sessions, &removed);
        cfg.can_log_file = teleopd::session_log_path(cfg.can_log_file, number, std::time(nullptr), ::getpid());
        std::printf("teleopd: CAN log %s (rotates at %u MB; the last %u sessions kept%s%s)\n", cfg.can_log_file.c_str(),
                    cfg.can_log_max_mb, cfg.can_log_sessions, n > 0 ? ", removed " : "", removed.c_str());
    }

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

    int code = Exit::kOk;
    auto box = teleopd::Box::create(cfg, &error, &code);
    if (g_stop_signal != 0) {
        std::printf("teleopd: %s during start-up, stopping safely\n", strsignal(g_stop_signal));
        if (box) {
            box->trip();
            box->shutdown(plan);
        }
        return Exit::kOk;
    }
    if (!box) {
        std::fprintf(stderr, "teleopd: %s\n", error.c_str());
        return code;
    }

    // From here signals go to this thread's sigtimedwait only: block them before any loop thread exists.
    sigset_t sigs;
    sigemptyset(&sigs);
    for (int s : {SIGINT, SIGTERM, SIGUSR1}) sigaddset(&sigs, s);
    pthread_sigmask(SIG_BLOCK, &sigs, nullptr);

    rt::PeriodicRunner runner(plan);
    int lowest = 99;
    for (const rt::StepLoop& l : box->loops()) {
        runner.add(*l.step, l.config);
        lowest = l.config.priority < lowest ? l.config.priority : lowest;
    }
    Trip trip;
    trip.box = box.get();
    rt::SupervisorConfig supervision;
    supervision.stall_timeout = static_cast<rt::Nanos>(cfg.rt.stall_trip_ms) * rt::kMillisecond;
    rt::RateSupervisor supervisor(supervision, trip);
    for (std::size_t i = 0; i < runner.size(); ++i)
        supervisor.watch(runner.config(i).name, runner.counters(i), runner.config(i).period);
    rt::LoopConfig sc;
    sc.name = app::kSupervisorLoop;
    sc.period = 10 * rt::kMillisecond;
    sc.priority = lowest > 1 ? lowest - 1 : 0;
    runner.add(supervisor, sc);
    // Unwatched by the supervisor: a SCHED_OTHER loop may lag under load without anything being unsafe.
    teleopd::ChoresInputs ci;
    ci.box = box.get();
    ci.runner = &runner;
    ci.tripped = &trip.tripped;
    ci.signals = sigs;
    ci.start_signal = &g_stop_signal;
    ci.duration = rt::from_seconds(args.duration_s);
    teleopd::Journal journal(cfg, runner);
    ci.journal = &journal;
    teleopd::Chores chores(ci);
    rt::LoopConfig cc;
    cc.name = app::kChoresLoop;
    cc.period = teleopd::kChoresPeriod;
    cc.priority = cfg.rt.telemetry.priority;
    cc.cpu = cfg.rt.telemetry.cpu;
    runner.add(chores, cc);
    // The "loops" channel's index i is named by rt/app/loop_names.hpp for the viewers: a
    // programming error if the runner's order ever differs from it.
    for (std::size_t i = 0; i < runner.size(); ++i) {
        const char* n = app::loop_name(config::to_string(cfg.role), i);
        if (n == nullptr || runner.config(i).name != n) {
            std::fprintf(stderr, "teleopd: internal error: loop %zu is %s, rt/app/loop_names.hpp names it %s\n", i,
                         runner.config(i).name.c_str(), n != nullptr ? n : "nothing");
            std::abort();
        }
    }

    if (const std::string e = runner.start(); !e.empty()) {
        std::fprintf(stderr, "teleopd: %s\n", e.c_str());
        return Exit::kRealtime;
    }
    std::printf("teleopd: %s running (%s), telemetry segment %s, key fingerprint %s (teleop-keygen --check on the "
                "other box prints the same)\n",
                config::to_string(cfg.role), plan.fifo ? "SCHED_FIFO" : "SCHED_OTHER",
                ipc::segment_path(teleopd::telemetry_name(cfg)).c_str(), key_fingerprint(cfg).c_str());
    std::fflush(stdout);

    code = report_stop(chores.wait(), chores, supervisor, cfg);
    box->trip();  // the last ticks before the loops stop: zero force, hold
    const timespec settle{0, 50'000'000};
    nanosleep(&settle, nullptr);
    runner.stop();
    runner.join();
    box->shutdown(plan);
    if (const std::string l = box->flush_logs(INT64_MAX); !l.empty()) std::fprintf(stderr, "teleopd: %s\n", l.c_str());
    print_loops(runner);
    box->print_summary(stdout);
    if (!args.results.empty() && !box->write_results(args.results, &error)) {
        std::fprintf(stderr, "teleopd: %s\n", error.c_str());
        if (code == Exit::kOk) code = Exit::kFault;
    }
    return code;
}
