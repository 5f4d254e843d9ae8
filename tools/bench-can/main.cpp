// bench-can: the hand's 1 kHz CAN schedule on the emulated bus.
//   can_bus_load_pct       worst 1 ms window of wire time, worst-case bit stuffing (the budget's figure)
//   can_bus_load_exact_pct mean wire time with each frame's exact stuffing (what a real bus would see)
//   can_split_tick_offset_us_<O>_*  the tick split as the slave box runs it (Hand::request at the
//                          tick, Hand::send_setpoints O µs later; O = 200 is app::setpoint_offset),
//                          measured on what the emulated bus carried (can::WireLog): the worst
//                          sliding 1 ms window (worst-case and exact stuffing), when the GET P
//                          (even) and GET SG (odd) tick's last frame ends, the longest a SET P queued
//   hand_tick_cpu_ns       median CPU time of one Hand::step (decode the replies, encode the requests)
//   hand_tick_vs_raw_io_ratio  that, over a baseline tick sending the same frames pre-encoded
//   hand_tick_socketpair_ns  one Hand::step on the SocketCAN backend (read/write syscalls) through
//                          socketpair(AF_UNIX, SOCK_SEQPACKET) bridged to the emulated hand, and
//                          its ratio over the same frames written/read raw on that socket
// Each figure is the median over several runs; clock overhead is measured and subtracted.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <linux/can.h>
#include <sys/socket.h>
#include <thread>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <vector>

#include "drivers/hand_emu/bridged.hpp"
#include "drivers/barrett/hand.hpp"
#include "drivers/can/emu_bus.hpp"
#include "drivers/can/fd_bridge.hpp"
#include "drivers/can/emu_port.hpp"
#include "drivers/can/socketcan.hpp"
#include "drivers/can/wire_log.hpp"
#include "drivers/hand_emu/bus_budget.hpp"
#include "drivers/hand_emu/hand_emu.hpp"
#include "tests/support/objects_file.hpp"
#include "rt/version.hpp"

using namespace teleop;

namespace {

// CLOCK_MONOTONIC (vDSO, ~20 ns) rather than CLOCK_THREAD_CPUTIME_ID (a syscall, ~1 µs here,
// larger than the tick itself); the median over thousands of single-threaded ticks is the CPU
// time of an unpreempted tick.
rt::Nanos cpu_now() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<rt::Nanos>(ts.tv_sec) * rt::kSecond + ts.tv_nsec;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

// The emulated bus with the hand on it (the tennis ball, from the source tree's objects file) and
// the driver started: every frame charged worst-case stuffing, or its exact length.
struct BenchHand {
    can::EmuBus bus;
    can::EmuPort host{bus};
    hand_emu::HandEmuConfig hc = [] {
        hand_emu::HandEmuConfig c;
        c.object = &teleop::test::object("tennis-ball");
        return c;
    }();
    hand_emu::HandEmu hand{bus, hc};
    barrett::Hand driver{host, barrett::HandConfig{}};
    explicit BenchHand(bool exact) : bus(config(exact)) {
        host.add_filter(0x000, 0x3E0, true);  // the pucks' replies
        if (const std::string err = driver.start(); !err.empty()) {
            std::fprintf(stderr, "bench-can: %s\n", err.c_str());
            std::exit(1);
        }
    }
    static can::EmuBus::Config config(bool exact) {
        can::EmuBus::Config bc;
        bc.worst_case_stuffing = !exact;
        return bc;
    }
};

struct RunResult {
    double worst_load_pct, mean_exact_pct, tick_ns, poll_ns;
};

RunResult run(bool exact, int ticks, double overhead_ns) {
    BenchHand h(exact);
    can::EmuBus& bus = h.bus;
    barrett::Hand& driver = h.driver;
    can::EmuPort& host = h.host;
    rt::Nanos t = bus.now();
    rt::Nanos busy_prev = bus.busy_until(t), worst = 0;
    const rt::Nanos busy_start = busy_prev, t_start = t;
    std::vector<double> tick_ns, poll_ns;
    tick_ns.reserve(static_cast<std::size_t>(ticks));
    poll_ns.reserve(static_cast<std::size_t>(ticks));
    can::Frame f;
    for (int i = 0; i < ticks; ++i) {
        const double s = 1e-3 * i;
        for (int d = 0; d < 3; ++d) driver.set_target(d, 0.7 + 0.3 * std::sin(2 * barrett::kPi * 0.5 * s));
        driver.set_target(3, 1.0 + 0.2 * std::sin(2 * barrett::kPi * 0.2 * s));
        const rt::Nanos c0 = cpu_now();
        driver.step(t);
        const rt::Nanos c1 = cpu_now();
        tick_ns.push_back(static_cast<double>(c1 - c0) - overhead_ns);
        bus.advance_to(t + rt::kMillisecond);
        const rt::Nanos busy = bus.busy_until(t + rt::kMillisecond);
        worst = std::max(worst, busy - busy_prev);
        busy_prev = busy;
        t += rt::kMillisecond;
    }
    // baseline: the same traffic with no protocol work -- pre-encoded frames sent raw (group GET P
    // + one SET P, then group GET SG + three SET P, like the schedule) and the replies drained
    can::Frame even[2], odd[4];
    even[0].id = 0x405, even[0].dlc = 1, even[0].data[0] = 48;
    odd[0].id = 0x405, odd[0].dlc = 1, odd[0].data[0] = 25;
    for (int k = 0; k < 4; ++k) {
        can::Frame& sp = k == 0 ? even[1] : odd[k];
        sp.id = static_cast<std::uint32_t>(11 + k), sp.dlc = 6, sp.data[0] = 0xB0;
    }
    for (int i = 0; i < ticks; ++i) {
        const rt::Nanos c0 = cpu_now();
        while (host.receive(f, 0) == can::RxStatus::kFrame) {}
        if (i % 2 == 0)
            for (const can::Frame& x : even) host.send(x);
        else
            for (const can::Frame& x : odd) host.send(x);
        const rt::Nanos c1 = cpu_now();
        poll_ns.push_back(static_cast<double>(c1 - c0) - overhead_ns);
        bus.advance_to(t + rt::kMillisecond);
        t += rt::kMillisecond;
    }
    t -= static_cast<rt::Nanos>(ticks) * rt::kMillisecond;
    const double mean = 100.0 * static_cast<double>(busy_prev - busy_start) / static_cast<double>(t - t_start);
    return RunResult{100.0 * static_cast<double>(worst) / static_cast<double>(rt::kMillisecond), mean,
                     median(tick_ns), median(poll_ns)};
}

// The split tick (docs/performance.md §1) in virtual time, as the slave box's world and hand-io run
// it: the bus (and the pucks on it) up to the tick, request(); up to tick + offset, send_setpoints().
hand_emu::BusBudget split_tick(rt::Nanos offset, bool exact, int ticks) {
    BenchHand h(exact);
    can::EmuBus& bus = h.bus;
    barrett::Hand& driver = h.driver;
    can::WireLog log(static_cast<std::size_t>(ticks) * 8 + 64);
    rt::Nanos t = (bus.now() / rt::kMillisecond + 1) * rt::kMillisecond;
    bus.advance_to(t);
    bus.set_tap(&log);
    for (int i = 0; i <= ticks; ++i) {  // and the next tick's request, which ends the last tick
        const double s = 1e-3 * i;
        for (int d = 0; d < 3; ++d) driver.set_target(d, 0.7 + 0.3 * std::sin(2 * barrett::kPi * 0.5 * s));
        driver.set_target(3, 1.0 + 0.2 * std::sin(2 * barrett::kPi * 0.2 * s));
        bus.advance_to(t);
        driver.request(t);
        bus.advance_to(t + offset);
        driver.send_setpoints();
        t += rt::kMillisecond;
    }
    bus.advance_to(t);
    if (log.lost() != 0) {
        std::fprintf(stderr, "bench-can: the wire log lost %zu frames\n", log.lost());
        std::exit(1);
    }
    return hand_emu::measure_bus_budget(log, rt::kMillisecond);
}

struct SocketpairResult {
    double tick_ns = -1, raw_io_ns = -1;
};

SocketpairResult socketpair_tick_ns(int ticks, double overhead_ns) {
    int sv[2];
    if (::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv) != 0) return {};
    std::string err;
    auto sock = can::SocketCanBus::from_fd(sv[0], &err);
    can::EmuBus bus;
    const hand_emu::HandEmuConfig hc = hand_emu::bridged_hand_config();
    hand_emu::HandEmu hand(bus, hc);
    can::FdBridge bridge(bus, sv[1]);
    barrett::HandConfig dc = hand_emu::bridged_driver_config();
    barrett::Hand driver(*sock, dc);
    std::atomic<bool> stop{false};
    std::thread runner([&] {  // start-up in real time against the bridge
        const rt::Nanos t0 = cpu_now();
        while (!stop.load(std::memory_order_acquire)) {
            bridge.pump();
            bus.advance_to(cpu_now() - t0);
            std::this_thread::sleep_for(std::chrono::microseconds(100));
        }
    });
    const std::string e = driver.start();
    stop.store(true, std::memory_order_release);
    runner.join();
    if (!e.empty()) {
        std::fprintf(stderr, "bench-can: socketpair start-up: %s\n", e.c_str());
        ::close(sv[1]);
        return {};
    }
    std::vector<double> ns;
    ns.reserve(static_cast<std::size_t>(ticks));
    rt::Nanos t = bus.now();
    for (int i = 0; i < ticks; ++i) {
        for (int d = 0; d < 4; ++d) driver.set_target(d, 0.5 + 0.1 * std::sin(1e-3 * i));
        const rt::Nanos c0 = cpu_now();
        driver.step(t);
        const rt::Nanos c1 = cpu_now();
        ns.push_back(static_cast<double>(c1 - c0) - overhead_ns);
        bridge.pump();
        t += rt::kMillisecond;
        bus.advance_to(t);
    }
    // baseline: the same frames, pre-encoded, written and the replies read on the same socket
    std::vector<double> raw;
    raw.reserve(static_cast<std::size_t>(ticks));
    can::Frame even[2], odd[4], f;
    even[0].id = 0x405, even[0].dlc = 1, even[0].data[0] = 48;
    odd[0].id = 0x40D, odd[0].dlc = 1, odd[0].data[0] = 25;
    for (int k = 0; k < 4; ++k) {
        can::Frame& sp = k == 0 ? even[1] : odd[k];
        sp.id = static_cast<std::uint32_t>(11 + k), sp.dlc = 6, sp.data[0] = 0xB0;
        const std::int32_t c = 40000;
        std::memcpy(sp.data + 2, &c, 4);
    }
    for (int i = 0; i < ticks; ++i) {
        const rt::Nanos c0 = cpu_now();
        while (sock->receive(f, 0) == can::RxStatus::kFrame) {}
        if (i % 2 == 0)
            for (const can::Frame& x : even) sock->send(x);
        else
            for (const can::Frame& x : odd) sock->send(x);
        const rt::Nanos c1 = cpu_now();
        raw.push_back(static_cast<double>(c1 - c0) - overhead_ns);
        bridge.pump();
        t += rt::kMillisecond;
        bus.advance_to(t);
    }
    ::close(sv[1]);
    return SocketpairResult{median(ns), median(raw)};
}

}  // namespace

int main(int argc, char** argv) {
    if (teleop::answered_help_or_version(argc, argv, "bench-can", "usage: bench-can\n  the CAN schedule's bus load and the hand tick's cost, as key: value lines (docs/can-schedule.md)\n")) return 0;
    std::vector<double> ov;
    for (int i = 0; i < 20000; ++i) {
        const rt::Nanos a = cpu_now();
        const rt::Nanos b = cpu_now();
        ov.push_back(static_cast<double>(b - a));
    }
    const double overhead = median(ov);
    constexpr int kRuns = 5, kTicks = 4000;
    std::vector<double> load, exact, tick, poll;
    for (int r = 0; r < kRuns; ++r) {
        const RunResult w = run(false, kTicks, overhead);
        const RunResult x = run(true, kTicks / 4, overhead);
        load.push_back(w.worst_load_pct);
        exact.push_back(x.mean_exact_pct);
        tick.push_back(w.tick_ns);
        poll.push_back(w.poll_ns);
    }
    const double tick_med = median(tick), poll_med = std::max(1.0, median(poll));
    const SocketpairResult sp = socketpair_tick_ns(4000, overhead);
    std::printf("can_bus_load_pct: %.1f\n", median(load));
    std::printf("can_bus_load_exact_pct: %.1f\n", median(exact));
    for (const int us : {0, 100, 200, 300, 400, 500}) {
        const rt::Nanos off = us * rt::kMicrosecond;
        const hand_emu::BusBudget w = split_tick(off, false, 2000), x = split_tick(off, true, 2000);
        const auto key = [us](const char* what) {
            static char k[96];
            std::snprintf(k, sizeof k, "can_split_tick_offset_us_%d_%s", us, what);
            return k;
        };
        std::printf("%s: %.1f\n", key("worst_window_pct"), w.worst_window_pct);
        std::printf("%s: %.1f\n", key("worst_window_exact_pct"), x.worst_window_pct);
        std::printf("%s: %.0f\n", key("even_tick_end_us"), 1e-3 * static_cast<double>(w.position_tick_end));
        std::printf("%s: %.0f\n", key("odd_tick_end_us"), 1e-3 * static_cast<double>(w.strain_tick_end));
        std::printf("%s: %.0f\n", key("setpoint_wait_max_us"), 1e-3 * static_cast<double>(w.setpoint_wait_max));
    }
    std::printf("hand_tick_cpu_ns: %.0f\n", tick_med);
    std::printf("hand_raw_io_baseline_ns: %.0f\n", median(poll));
    std::printf("hand_tick_vs_raw_io_ratio: %.2f\n", tick_med / poll_med);
    std::printf("hand_tick_socketpair_ns: %.0f\n", sp.tick_ns);
    std::printf("socketpair_raw_io_baseline_ns: %.0f\n", sp.raw_io_ns);
    std::printf("hand_tick_socketpair_vs_raw_io_ratio: %.2f\n", sp.tick_ns / std::max(1.0, sp.raw_io_ns));
    std::printf("clock_overhead_ns: %.0f\n", overhead);
    std::printf("runs: %d\n", kRuns);
    return 0;
}
