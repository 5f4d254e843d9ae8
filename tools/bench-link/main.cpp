// bench-link: our link's round trip on loopback against a bare UDP ping-pong of the same 200-byte
// datagram, in the same run. Link = encode + HMAC sign + send, then receive + peer check + header
// check + verify + replay window + decode, on both sides of every round trip. Both variants use
// the same sockets and the same poll(2) wait, so the ratio is the protocol's cost, not the I/O's.
// Prints `key: value` lines; figures are medians over runs of per-run medians.
// `bench-link --flood [seconds]` measures the link under a 100 k/s flood instead (flood.hpp).
#include <poll.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <thread>
#include <vector>

#include "ipc/link/auth.hpp"
#include "tools/bench-link/app_ticks.hpp"
#include "tools/bench-link/flood.hpp"
#include "tools/bench-link/haptic.hpp"
#include "tools/bench-link/haptic_realtime.hpp"
#include "tools/bench-link/in_system_rtt.hpp"
#include "ipc/link/endpoint.hpp"
#include "ipc/link/replay.hpp"
#include "ipc/link/udp.hpp"
#include "ipc/link/wire.hpp"
#include "rt/version.hpp"

using namespace teleop::link;

namespace {

std::int64_t now_ns() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

bool wait_readable(int fd, int timeout_ms) {
    pollfd p{fd, POLLIN, 0};
    return ::poll(&p, 1, timeout_ms) == 1;
}

struct Side {
    UdpDatagram udp;
    Mac mac;
    ReplayWindow replay{64};
    Packet out, in;
    Bytes tx{}, rx{};
    std::uint64_t seq = 0;
    std::uint64_t bad = 0;

    void send(bool secure, Role role, std::int64_t t) {
        if (secure) {
            out.header.kind = Kind::kData;
            out.header.role = role;
            out.header.session = 1;
            out.header.seq = ++seq;
            out.header.send_time = t;
            out.command.finger[0] = static_cast<double>(seq);
            out.report.angle[0] = static_cast<double>(seq);
            encode(out, tx);
            mac.sign(tx);
        } else {
            tx[0] = static_cast<std::uint8_t>(++seq);
        }
        udp.send(tx.data(), tx.size());
    }
    // Returns false on timeout.
    bool receive(bool secure, const PeerAddr& peer) {
        if (!wait_readable(udp.fd(), 1000)) return false;
        std::size_t len = 0;
        PeerAddr from;
        if (udp.recv(rx.data(), rx.size(), &len, &from) != IoStatus::kOk) return false;
        if (!secure) return true;
        if (!(from == peer) || check_header(rx.data(), len) != DecodeStatus::kOk || !mac.verify(rx.data()) ||
            replay.check(peek_seq(rx.data())) != ReplayVerdict::kFresh ||
            decode(rx.data(), len, &in) != DecodeStatus::kOk) {
            ++bad;
            return true;
        }
        replay.accept(in.header.seq);
        return true;
    }
};

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : v[v.size() / 2];
}

double percentile(std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

// One run of `n` round trips; returns the per-round-trip times in µs.
std::vector<double> run(bool secure, int n, const Key& key, std::uint64_t* bad) {
    Side client, server;
    std::string err;
    if (!client.udp.open({0x7F000001, 0}, {}, &err) || !server.udp.open({0x7F000001, 0}, {}, &err)) {
        std::fprintf(stderr, "bench-link: %s\n", err.c_str());
        std::exit(1);
    }
    client.udp.set_peer(server.udp.local());
    server.udp.set_peer(client.udp.local());
    client.mac = Mac(key);
    server.mac = Mac(key);
    std::atomic<bool> stop{false};
    std::thread pong([&] {
        while (!stop.load(std::memory_order_relaxed)) {
            if (!wait_readable(server.udp.fd(), 20)) continue;
            if (server.receive(secure, client.udp.local())) server.send(secure, Role::kSlave, now_ns());
        }
    });
    std::vector<double> rtt;
    rtt.reserve(static_cast<std::size_t>(n));
    for (int i = 0; i < n + 200; ++i) {  // the first 200 warm caches and the scheduler
        const std::int64_t t0 = now_ns();
        client.send(secure, Role::kMaster, t0);
        if (!client.receive(secure, server.udp.local())) {
            std::fprintf(stderr, "bench-link: no reply within 1 s\n");
            std::exit(1);
        }
        const std::int64_t t1 = now_ns();
        if (i >= 200) rtt.push_back(static_cast<double>(t1 - t0) * 1e-3);
    }
    stop = true;
    pong.join();
    *bad += client.bad + server.bad;
    return rtt;
}

// CPU cost of the protocol alone: one packet encoded, signed, verified and decoded.
double codec_auth_us(const Key& key, int n) {
    Packet p, q;
    Bytes b{};
    const Mac mac(key);
    const std::int64_t t0 = now_ns();
    std::uint64_t ok = 0;
    for (int i = 0; i < n; ++i) {
        p.header.seq = static_cast<std::uint64_t>(i) + 1;
        p.header.session = 1;
        encode(p, b);
        mac.sign(b);
        ok += mac.verify(b.data()) && decode(b.data(), b.size(), &q) == DecodeStatus::kOk;
    }
    const std::int64_t t1 = now_ns();
    if (ok != static_cast<std::uint64_t>(n)) std::fprintf(stderr, "bench-link: codec self-check failed\n");
    return static_cast<double>(t1 - t0) * 1e-3 / n;
}

// One link step of each side as the loops run it (poll: drain + verify + decode + supervise, then
// send: encode + sign + sendto), over loopback UDP in lockstep; median wall time per step in µs.
void endpoint_steps(const Key& key, int ticks, double* master_us, double* slave_us) {
    UdpDatagram mu, su;
    std::string err;
    if (!mu.open({0x7F000001, 0}, {}, &err) || !su.open({0x7F000001, 0}, {}, &err)) {
        std::fprintf(stderr, "bench-link: %s\n", err.c_str());
        std::exit(1);
    }
    mu.set_peer(su.local());
    su.set_peer(mu.local());
    EndpointConfig c;
    c.role = Role::kMaster;
    c.peer = su.local();
    Endpoint master(c, key, mu, NonceSource(1));
    c.role = Role::kSlave;
    c.peer = mu.local();
    Endpoint slave(c, key, su, NonceSource(2));
    std::vector<double> m, s;
    m.reserve(static_cast<std::size_t>(ticks));
    s.reserve(static_cast<std::size_t>(ticks));
    MasterCommand cmd;
    SlaveReport rep;
    for (int i = 0; i < ticks + 100; ++i) {
        const std::int64_t now = static_cast<std::int64_t>(i + 1) * 1'000'000;  // virtual 1 ms ticks
        cmd.finger[0] = i * 1e-3;
        const std::int64_t t0 = now_ns();
        master.poll(now);
        master.send(now, cmd);
        const std::int64_t t1 = now_ns();
        slave.poll(now);
        slave.send(now, rep);
        const std::int64_t t2 = now_ns();
        if (i >= 100) {
            m.push_back(static_cast<double>(t1 - t0) * 1e-3);
            s.push_back(static_cast<double>(t2 - t1) * 1e-3);
        }
    }
    if (!master.established() || !slave.established() || slave.counters().total_drops() != 0) {
        std::fprintf(stderr, "bench-link: endpoints did not stay up\n");
        std::exit(1);
    }
    *master_us = median(m);
    *slave_us = median(s);
}

}  // namespace

int main(int argc, char** argv) {
    if (teleop::answered_help_or_version(argc, argv, "bench-link",
                                         "usage: bench-link [RUNS [ROUND_TRIPS]]   the link's cost and RTT over loopback\n"
                                         "       bench-link --flood [SECONDS]       a forged-packet flood against one endpoint\n"
                                         "       bench-link --haptic [SEED]         only the haptic delay in lockstep\n"
                                         "       bench-link --haptic-rt [SECONDS]   only the haptic delay in real time (two teleopd)\n"))
        return 0;
    if (argc > 1 && std::string(argv[1]) == "--haptic")  // [SEED]: the lockstep runner's
        return teleop::bench::print_haptic_delay_lockstep(argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 42) ? 0 : 1;
    if (argc > 1 && std::string(argv[1]) == "--haptic-rt")  // [SECONDS] of the teleopd pair
        return teleop::bench::print_haptic_delay_realtime(argc > 2 ? std::atof(argv[2]) : 20.0) ? 0 : 1;
    if (argc > 1 && std::string(argv[1]) == "--flood") {
        std::string e;
        if (!crypto_ready(&e)) return 1;
        return teleop::bench::flood_main(argc > 2 ? std::atof(argv[2]) : 5.0);
    }
    const int runs = argc > 1 ? std::atoi(argv[1]) : 7;
    const int n = argc > 2 ? std::atoi(argv[2]) : 3000;
    std::string err;
    if (!crypto_ready(&err)) {
        std::fprintf(stderr, "bench-link: %s\n", err.c_str());
        return 1;
    }
    std::array<std::uint8_t, kKeySize> raw{};
    for (std::size_t i = 0; i < raw.size(); ++i) raw[i] = static_cast<std::uint8_t>(i * 7 + 1);
    const Key key(raw);
    std::vector<double> raw_med, link_med, raw_p99, link_p99, codec, step_m, step_s;
    std::uint64_t bad = 0;
    for (int r = 0; r < runs; ++r) {  // interleaved, so drift in the machine's load hits both
        const auto a = run(false, n, key, &bad);
        const auto b = run(true, n, key, &bad);
        raw_med.push_back(median(a));
        link_med.push_back(median(b));
        raw_p99.push_back(percentile(a, 0.99));
        link_p99.push_back(percentile(b, 0.99));
        codec.push_back(codec_auth_us(key, 20000));
        double sm = 0, ss = 0;
        endpoint_steps(key, 5000, &sm, &ss);
        step_m.push_back(sm);
        step_s.push_back(ss);
    }
    // the applications' ticks: the demo's scenario for 40 s of virtual time (homing, four objects)
    teleop::bench::AppTicks at;
    if (!teleop::bench::app_ticks(40.0, &at, &err)) {
        std::fprintf(stderr, "bench-link: %s\n", err.c_str());
        return 1;
    }
    const double raw_rtt = median(raw_med), link_rtt = median(link_med);
    std::printf("packet_bytes: %zu\n", kPacketSize);
    std::printf("runs: %d\n", runs);
    std::printf("round_trips_per_run: %d\n", n);
    std::printf("raw_udp_rtt_us: %.2f\n", raw_rtt);
    std::printf("link_udp_rtt_us: %.2f\n", link_rtt);
    std::printf("raw_udp_rtt_p99_us: %.2f\n", median(raw_p99));
    std::printf("link_udp_rtt_p99_us: %.2f\n", median(link_p99));
    std::printf("link_codec_auth_us_per_packet: %.3f\n", median(codec));
    std::printf("link_master_step_us: %.3f\n", median(step_m));
    std::printf("link_slave_step_us: %.3f\n", median(step_s));
    std::printf("link_rejected_packets: %llu\n", static_cast<unsigned long long>(bad));
    std::printf("udp_rtt_ratio_vs_raw: %.3f\n", raw_rtt > 0 ? link_rtt / raw_rtt : 0.0);
    // §2: the round trip the running system measures (timestamped, NTP style), both link loops
    // at 1 kHz on their own threads, against the bare ping-pong above, in the same run
    std::vector<double> in_sys;
    if (!teleop::bench::in_system_rtt(key, 3000, &in_sys, &err)) {
        std::fprintf(stderr, "bench-link: %s\n", err.c_str());
        return 1;
    }
    const double in_sys_p50 = percentile(in_sys, 0.5);
    std::printf("link_rtt_in_system_samples: %zu\n", in_sys.size());
    std::printf("link_rtt_in_system_us_p50: %.2f\n", in_sys_p50);
    std::printf("link_rtt_in_system_us_p99: %.2f\n", percentile(in_sys, 0.99));
    std::printf("link_rtt_in_system_us_max: %.2f\n", percentile(in_sys, 1.0));
    std::printf("link_rtt_in_system_ratio_vs_raw: %.3f\n", raw_rtt > 0 ? in_sys_p50 / raw_rtt : 0.0);
    std::printf("app_ticks: %zu\n", at.master_us.size());
    std::printf("master_tick_cpu_us: %.2f\n", median(at.master_us));
    std::printf("master_tick_p99_us: %.2f\n", percentile(at.master_us, 0.99));
    std::printf("master_device_loop_us: %.2f\n", median(at.master_device_us));
    std::printf("slave_tick_cpu_us: %.2f\n", median(at.slave_us));
    std::printf("slave_tick_p99_us: %.2f\n", percentile(at.slave_us, 0.99));
    std::printf("slave_device_loop_us: %.2f\n", median(at.slave_device_us));
    std::printf("tick_note: a tick is the sum of a box's loops for 1 ms; the device loops include the emulated devices' physics\n");
    // Each loop on its own (wall time of its steps per 1 ms in lockstep, one thread): the
    // product's loops apart from the emulated world (devices' physics, operator, objects).
    double worst_p99 = 0;
    std::string worst_name;
    for (const teleop::bench::LoopTimes& l : at.loops) {
        std::string id = l.name;
        for (char& c : id)
            if (c == '/' || c == '-') c = '_';
        const double p50 = percentile(l.us, 0.5), p99 = percentile(l.us, 0.99);
        std::printf("%s_%s_us_p50: %.2f\n", l.world ? "world" : "loop", id.c_str(), p50);
        std::printf("%s_%s_us_p99: %.2f\n", l.world ? "world" : "loop", id.c_str(), p99);
        if (!l.world && p99 > worst_p99) {
            worst_p99 = p99;
            worst_name = l.name;
        }
    }
    std::printf("product_tick_cpu_us_p99_max: %.2f\n", worst_p99);
    std::printf("product_tick_p99_max_loop: %s\n", worst_name.c_str());
    std::printf("lockstep_speedup: %.1f\n", at.lockstep_speedup);
    const bool haptic = teleop::bench::print_haptic_delay_lockstep();
    const bool haptic_rt = teleop::bench::print_haptic_delay_realtime(20.0);
    return bad == 0 && haptic && haptic_rt ? 0 : 1;
}
