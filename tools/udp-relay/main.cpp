// udp-relay: a fault-injecting UDP relay between teleopd master and slave, for the system tests.
// The master's link.peer is the relay's master-side port, the slave's link.peer its slave-side port;
// the relay forwards each way through the same seeded fault engine the lockstep tests use
// (MemoryLink: delay, jitter, loss, burst loss, reorder, duplication, corruption), and can forge
// packets from another address, with another key, or replay old ones. Loopback only, bounded by
// --duration, seeded by --seed; prints `key: value` statistics at exit.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <deque>
#include <poll.h>
#include <string>

#include "ipc/link/auth.hpp"
#include "ipc/link/memory_link.hpp"
#include "ipc/link/udp.hpp"
#include "tools/udp-relay/options.hpp"
#include "rt/version.hpp"

using namespace teleop::link;
using teleop::rt::Nanos;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

Nanos now_ns() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<Nanos>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

struct Forgery {
    std::uint64_t from_other_address = 0, with_other_key = 0, replays = 0;
};

}  // namespace

int main(int argc, char** argv) {
    if (teleop::answered_help_or_version(argc, argv, "udp-relay", relay::usage())) return 0;
    relay::Options o;
    std::string err;
    if (!relay::parse(argc, argv, &o, &err)) {
        std::fprintf(stderr, "udp-relay: %s\n%s", err.c_str(), relay::usage());
        return 2;
    }
    const PeerAddr relay_m{0x7F000001, o.listen_master}, relay_s{0x7F000001, o.listen_slave};
    UdpDatagram to_master, to_slave, rogue;
    if (!to_master.open(relay_m, o.master, &err) || !to_slave.open(relay_s, o.slave, &err) ||
        !rogue.open({0x7F000001, 0}, o.slave, &err)) {
        std::fprintf(stderr, "udp-relay: %s\n", err.c_str());
        return 1;
    }
    Mac forge_mac;
    if (!o.forge_key.empty()) {
        Key k;
        if (!load_key_file(o.forge_key, &k, &err)) {
            std::fprintf(stderr, "udp-relay: --forge-key: %s\n", err.c_str());
            return 1;
        }
        forge_mac = Mac(k);
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);

    // End a of the engine is the master side, end b the slave side; addresses are the real ends.
    MemoryLink engine(o.seed, o.master, o.slave, 4096);
    engine.set_faults_a_to_b(o.m2s ? o.faults : LinkFaults{});
    engine.set_faults_b_to_a(o.s2m ? o.faults : LinkFaults{});
    const Nanos t0 = now_ns();
    std::deque<Bytes> history;  // recent master packets, for replays
    Forgery forged;
    std::uint64_t from_master = 0, from_slave = 0, strangers = 0, cut = 0, forwarded_m2s = 0,
                  forwarded_s2m = 0, oversize = 0;
    std::uint8_t buf[MemoryLink::kMaxDatagram];

    while (!g_stop) {
        const Nanos now = now_ns();
        if (o.duration > 0 && now - t0 >= o.duration) break;
        engine.advance(now);
        pollfd fds[2] = {{to_master.fd(), POLLIN, 0}, {to_slave.fd(), POLLIN, 0}};
        const timespec tick{0, 100'000};  // 0.1 ms: delays are honoured to about that
        ::ppoll(fds, 2, &tick, nullptr);
        const bool in_cut = o.cut_len > 0 && now - t0 >= o.cut_start && now - t0 < o.cut_start + o.cut_len;
        for (int side = 0; side < 2; ++side) {
            UdpDatagram& sock = side == 0 ? to_master : to_slave;
            const PeerAddr& expect = side == 0 ? o.master : o.slave;
            for (;;) {
                std::size_t len = 0;
                PeerAddr from;
                if (sock.recv(buf, sizeof buf, &len, &from) != IoStatus::kOk) break;
                if (!(from == expect)) { ++strangers; continue; }
                if (len > sizeof buf) { ++oversize; continue; }
                if (in_cut) { ++cut; continue; }
                Datagram& into = side == 0 ? engine.a() : engine.b();
                into.send(buf, len);
                if (side == 0) {
                    ++from_master;
                    if (len == kPacketSize && o.replay_every > 0) {
                        Bytes b{};
                        std::memcpy(b.data(), buf, len);
                        history.push_back(b);
                        if (history.size() > 512) history.pop_front();
                    }
                    const auto n = from_master;
                    if (o.forge_addr_every > 0 && n % o.forge_addr_every == 0) {
                        rogue.send(buf, len);  // a real packet, from an address the slave must refuse
                        ++forged.from_other_address;
                    }
                    if (o.replay_every > 0 && n % o.replay_every == 0 && history.size() > 100) {
                        const Bytes& old = history[history.size() - 1 - (n / o.replay_every) % 100];
                        engine.inject(true, old.data(), old.size(), o.master);
                        ++forged.replays;
                    }
                    if (!o.forge_key.empty() && o.forge_every > 0 && n % o.forge_every == 0 && len == kPacketSize) {
                        Bytes b{};
                        std::memcpy(b.data(), buf, len);
                        b[100] ^= 0x01;  // a different k_p, signed with the wrong key
                        forge_mac.sign(b);
                        engine.inject(true, b.data(), b.size(), o.master);
                        ++forged.with_other_key;
                    }
                } else {
                    ++from_slave;
                }
            }
        }
        // Deliver what the engine says is due.
        for (int side = 0; side < 2; ++side) {
            Datagram& out_of = side == 0 ? engine.b() : engine.a();  // b receives what a sent
            UdpDatagram& sock = side == 0 ? to_slave : to_master;
            for (;;) {
                std::size_t len = 0;
                PeerAddr from;
                if (out_of.recv(buf, sizeof buf, &len, &from) != IoStatus::kOk) break;
                sock.send(buf, len);
                ++(side == 0 ? forwarded_m2s : forwarded_s2m);
            }
        }
    }
    const LinkFaultStats& a = engine.stats_a_to_b();
    const LinkFaultStats& b = engine.stats_b_to_a();
    std::printf("relay_seed: %llu\n", static_cast<unsigned long long>(o.seed));
    std::printf("from_master: %llu\nfrom_slave: %llu\n", static_cast<unsigned long long>(from_master),
                static_cast<unsigned long long>(from_slave));
    std::printf("forwarded_m2s: %llu\nforwarded_s2m: %llu\n", static_cast<unsigned long long>(forwarded_m2s),
                static_cast<unsigned long long>(forwarded_s2m));
    const auto p = [](const char* k, std::uint64_t v) { std::printf("%s: %llu\n", k, static_cast<unsigned long long>(v)); };
    p("m2s_lost", a.lost); p("m2s_burst_lost", a.burst_lost); p("m2s_reordered", a.reordered);
    p("m2s_duplicated", a.duplicated); p("m2s_corrupted", a.corrupted); p("m2s_overflow", a.overflow);
    p("s2m_lost", b.lost); p("s2m_burst_lost", b.burst_lost); p("s2m_reordered", b.reordered);
    p("s2m_duplicated", b.duplicated); p("s2m_corrupted", b.corrupted); p("s2m_overflow", b.overflow);
    p("cut_dropped", cut); p("strangers_ignored", strangers); p("oversize_ignored", oversize);
    p("forged_other_address", forged.from_other_address); p("forged_other_key", forged.with_other_key);
    p("forged_replays", forged.replays);
    return 0;
}
