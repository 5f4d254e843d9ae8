// teleop-linktest --config FILE [--duration S]: the rig's link between the two boxes without any
// device, as libfranka's communication_test checks a robot's: the box's own config (role, peer,
// bind, key, lost_after), the same endpoint and UDP socket as teleopd, 1 kHz on an absolute time
// grid, neutral commands and reports. After S seconds of session it prints the RTT p50/p99/max in
// µs, the loss, the success rate over 100-cycle windows (worst and mean) and a verdict against
// link.lost_after; exit 0 on PASS, 1 on FAIL (no session, or the link would have been lost).
#include <cerrno>
#include <cinttypes>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <pthread.h>
#include <sched.h>
#include <string>

#include "rt/app/link_setup.hpp"
#include "rt/clocks.hpp"
#include "rt/config/config.hpp"
#include "rt/version.hpp"

using namespace teleop;

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

int usage(const char* why) {
    if (why) std::fprintf(stderr, "teleop-linktest: %s\n", why);
    std::fprintf(why ? stderr : stdout,
                 "usage: teleop-linktest --config FILE [--duration S] [--connect-timeout S]\n"
                 "  --config FILE          the box's teleopd config (role, link.*); stop teleopd first: same port\n"
                 "  --duration S           seconds of session to measure (default 10)\n"
                 "  --connect-timeout S    give up if no session comes up within S seconds (default 60)\n"
                 "Start it on the slave, then on the master. Exit 0 PASS, 1 FAIL, 2 config, 64 usage.\n"
                 "       teleop-linktest --help | --version\n");
    return why ? 64 : 0;
}

// One 100-cycle window after another: the worst and the mean success rate.
struct Windows {
    int in_window = 0, ok_in_window = 0;
    std::uint64_t windows = 0;
    double worst = 1.0, sum = 0.0;
    void cycle(bool fresh) {
        ok_in_window += fresh ? 1 : 0;
        if (++in_window < 100) return;
        const double rate = ok_in_window / 100.0;
        worst = rate < worst ? rate : worst;
        sum += rate;
        ++windows;
        in_window = ok_in_window = 0;
    }
};

void realtime_if_permitted(const config::TeleopConfig& cfg) {
    sched_param sp{};
    sp.sched_priority = cfg.rt.link.priority;
    if (sp.sched_priority > 0 && pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) != 0)
        std::printf("note: SCHED_FIFO %d not permitted (%s): measuring at SCHED_OTHER\n", sp.sched_priority,
                    std::strerror(errno));
}

}  // namespace

int main(int argc, char** argv) {
    if (answered_version(argc, argv, "teleop-linktest")) return 0;
    std::string path;
    double duration = 10, connect_timeout = 60;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--help" || a == "-h") return usage(nullptr);
        if (i + 1 >= argc) return usage("every option takes a value");
        const char* v = argv[++i];
        if (a == "--config") path = v;
        else if (a == "--duration") duration = std::atof(v);
        else if (a == "--connect-timeout") connect_timeout = std::atof(v);
        else return usage("unknown option");
    }
    if (path.empty() || !(duration > 0) || !(connect_timeout > 0)) return usage("--config FILE and positive seconds are required");
    config::TeleopConfig cfg;
    std::string error;
    if (!config::load_config(path, &cfg, &error)) {
        std::fprintf(stderr, "teleop-linktest: %s\n", error.c_str());
        return 2;
    }
    app::LinkParts link;
    if (!app::make_link(cfg, nullptr, 0, &link, &error)) {
        std::fprintf(stderr, "teleop-linktest: %s\n", error.c_str());
        return 2;
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    realtime_if_permitted(cfg);
    link::Endpoint& e = *link.endpoint;
    const bool master = cfg.role == config::Role::kMaster;
    std::printf("teleop-linktest: %s %s:%u <-> %s:%u, lost_after %u cycles, %.0f s of session\n", config::to_string(cfg.role),
                cfg.link.bind.c_str(), cfg.link.bind_port, cfg.link.peer.c_str(), cfg.link.peer_port, cfg.link.lost_after, duration);
    std::fflush(stdout);

    const rt::Nanos start = rt::monotonic_now();
    rt::Nanos t = start, up_at = -1;
    Windows w;
    std::uint64_t cycles = 0, missed = 0, losses = 0, epoch = 0;
    std::uint32_t worst_run = 0, run = 0;
    while (!g_stop) {
        t += rt::kMillisecond;
        const timespec ts{static_cast<time_t>(t / rt::kSecond), static_cast<long>(t % rt::kSecond)};
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && !g_stop) {}
        e.poll(t);
        if (master) e.send(t, link::MasterCommand{});
        else e.send(t, link::SlaveReport{});
        if (up_at < 0) {
            if (e.established()) { up_at = t; epoch = e.epoch(); std::printf("session up (epoch %" PRIu64 ")\n", epoch); std::fflush(stdout); }
            else if (t - start > rt::from_seconds(connect_timeout)) break;
            continue;
        }
        ++cycles;
        const bool fresh = e.fresh();
        missed += fresh ? 0 : 1;
        run = fresh ? 0 : run + 1;
        worst_run = run > worst_run ? run : worst_run;
        if (e.epoch() != epoch) { ++losses; epoch = e.epoch(); }
        w.cycle(fresh);
        if (t - up_at >= rt::from_seconds(duration)) break;
    }
    // The slave keeps answering a little longer, so the master's last cycles are not counted missed.
    for (const rt::Nanos end = t + 2 * rt::kSecond; !master && up_at >= 0 && !g_stop && t < end;) {
        t += rt::kMillisecond;
        const timespec ts{static_cast<time_t>(t / rt::kSecond), static_cast<long>(t % rt::kSecond)};
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
        e.poll(t);
        e.send(t, link::SlaveReport{});
    }
    if (up_at < 0) {
        std::printf("FAIL: no session with %s:%u within %.0f s (is the other side running, with the same key? compare "
                    "teleop-keygen --check fingerprints)\n", cfg.link.peer.c_str(), cfg.link.peer_port, connect_timeout);
        return 1;
    }
    const link::RttStats& rtt = e.supervision().rtt();
    const auto us = [](rt::Nanos n) { return 1e-3 * static_cast<double>(n); };
    std::printf("cycles %" PRIu64 ", missed %" PRIu64 " (loss %.3f %%), packets missing %" PRIu64 ", dropped %" PRIu64
                ", longest run of missed cycles %u\n",
                cycles, missed, cycles ? 100.0 * static_cast<double>(missed) / static_cast<double>(cycles) : 0.0,
                e.supervision().packets_missing(), e.counters().total_drops(), worst_run);
    std::printf("rtt us: n %" PRIu64 ", p50 %.0f, p99 %.0f, max %.0f (the network's, timestamped at the datagrams)\n",
                rtt.count(), us(rtt.quantile(0.5)), us(rtt.quantile(0.99)), us(rtt.max()));
    std::printf("success rate over 100-cycle windows: worst %.2f, mean %.3f (%" PRIu64 " windows)\n", w.worst,
                w.windows ? w.sum / static_cast<double>(w.windows) : 0.0, w.windows);
    const bool pass = worst_run < cfg.link.lost_after && losses == 0;
    std::printf("verdict: %s: longest run of missed cycles %u %s link.lost_after = %u%s\n", pass ? "PASS" : "FAIL", worst_run,
                pass ? "<" : ">=", cfg.link.lost_after, losses ? " (the session was lost and re-established)" : "");
    return pass ? 0 : 1;
}
