#include "tools/bench-link/flood.hpp"

#include <netinet/in.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "ipc/link/endpoint.hpp"
#include "ipc/link/udp.hpp"

namespace teleop::bench {
namespace {

using namespace teleop::link;

rt::Nanos mono() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<rt::Nanos>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

double pct(std::vector<double> v, double q) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

// Sends `rate` datagrams/s to `to` from its own socket (a foreign port) until told to stop, in
// batches of sendmmsg every 1 ms; `session` != 0 puts the live session id and plausible sequence
// numbers in the header, so only the tag is wrong.
struct Flooder {
    std::atomic<bool> stop{false};
    std::atomic<std::uint64_t> sent{0};
    std::atomic<std::uint64_t> session{0}, seq{0};
    void run(PeerAddr to, int rate) {
        const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_addr.s_addr = htonl(to.ip);
        a.sin_port = htons(to.port);
        constexpr int kBatch = 256;
        std::vector<Bytes> bufs(kBatch);
        std::vector<iovec> iov(kBatch);
        std::vector<mmsghdr> msgs(kBatch);
        // Paced by what should have been sent by now, so a late wake-up catches up in bursts.
        const rt::Nanos start = mono();
        std::uint64_t n = 0;
        while (!stop.load(std::memory_order_relaxed)) {
            const auto due = static_cast<std::uint64_t>(static_cast<double>(mono() - start) * 1e-9 * rate);
            const int batch = static_cast<int>(std::min<std::uint64_t>(due - std::min(due, n), kBatch));
            for (int i = 0; i < batch; ++i) {
                const auto u = static_cast<std::size_t>(i);
                Bytes& b = bufs[u];
                for (std::size_t k = 0; k < b.size(); ++k) b[k] = static_cast<std::uint8_t>((n * 2654435761u) >> (k % 24));
                if (const std::uint64_t s = session.load(std::memory_order_relaxed); s != 0) {
                    Packet pk;
                    pk.header.kind = Kind::kData;
                    pk.header.role = Role::kMaster;
                    pk.header.session = s;
                    pk.header.seq = seq.load(std::memory_order_relaxed) + 1 + n % 20;
                    encode(pk, b);  // tag bytes stay junk
                }
                ++n;
                iov[u] = {b.data(), b.size()};
                msgs[u] = {};
                msgs[u].msg_hdr.msg_name = &a;
                msgs[u].msg_hdr.msg_namelen = sizeof a;
                msgs[u].msg_hdr.msg_iov = &iov[u];
                msgs[u].msg_hdr.msg_iovlen = 1;
            }
            if (batch > 0) {
                const int k = ::sendmmsg(fd, msgs.data(), static_cast<unsigned>(batch), 0);
                if (k > 0) sent.fetch_add(static_cast<std::uint64_t>(k), std::memory_order_relaxed);
            }
            if (batch < kBatch) {
                const timespec ts{0, 200'000};
                nanosleep(&ts, nullptr);
            }
        }
        ::close(fd);
    }
};

}  // namespace

int flood_main(double seconds) {
    std::array<std::uint8_t, kKeySize> raw{};
    raw.fill(0x42);
    const Key key(raw);
    UdpDatagram mu, su;
    std::string err;
    if (!mu.open({0x7F000001, 0}, {}, &err) || !su.open({0x7F000001, 0}, {}, &err)) {
        std::fprintf(stderr, "bench-link: %s\n", err.c_str());
        return 1;
    }
    mu.set_peer(su.local());
    su.set_peer(mu.local());
    EndpointConfig c;
    c.lost_after = 20;
    c.role = Role::kMaster;
    c.peer = su.local();
    Endpoint master(c, key, mu, NonceSource());
    c.role = Role::kSlave;
    c.peer = mu.local();
    Endpoint slave(c, key, su, NonceSource());

    const char* phases[] = {"quiet", "foreign_junk", "foreign_session_id"};
    Flooder fl;
    std::thread th;
    rt::Nanos next = mono();
    std::printf("flood_rate_target_per_s: 100000\nlost_after: 20\nseconds_per_phase: %.1f\n", seconds);
    std::printf("slave_rcvbuf_bytes: %d\n", su.receive_buffer());
    for (int p = 0; p < 3; ++p) {
        if (p == 1) th = std::thread([&] { fl.run(su.local(), 100000); });
        const std::uint64_t losses0 = slave.counters().losses.load() + master.counters().losses.load();
        const std::uint64_t macs0 = slave.counters().mac_checks.load(), sent0 = fl.sent.load();
        const std::uint64_t drops0 = slave.counters().total_drops();
        const std::uint64_t gaps0 = slave.counters().losses_gap.load() + master.counters().losses_gap.load();
        std::uint64_t late = 0;  // cycles that started more than the loss window late: the VM stalled us
        std::vector<double> exec;
        exec.reserve(static_cast<std::size_t>(seconds * 1000) + 10);
        const rt::Nanos end = mono() + static_cast<rt::Nanos>(seconds * 1e9);
        std::uint64_t cycles = 0;
        while (mono() < end) {
            const rt::Nanos now = mono();
            master.poll(now);
            master.send(now, MasterCommand{});
            const rt::Nanos t0 = mono();
            slave.poll(t0);
            slave.send(t0, SlaveReport{});
            const rt::Nanos t1 = mono();
            if (p == 2) {
                fl.session.store(slave.session_id(), std::memory_order_relaxed);
                fl.seq.store(slave.peer_seq(), std::memory_order_relaxed);
            }
            if (cycles++ > 100) exec.push_back(static_cast<double>(t1 - t0) * 1e-3);
            if (now - next > 20 * rt::kMillisecond) ++late;
            next += rt::kMillisecond;
            if (next < now) next = now;
            const timespec ts{static_cast<time_t>(next / 1'000'000'000), static_cast<long>(next % 1'000'000'000)};
            clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
        }
        const std::uint64_t losses = slave.counters().losses.load() + master.counters().losses.load() - losses0;
        const std::uint64_t gaps = slave.counters().losses_gap.load() + master.counters().losses_gap.load() - gaps0;
        std::printf("%s_session_losses: %llu\n", phases[p], static_cast<unsigned long long>(losses));
        std::printf("%s_session_losses_by_gap: %llu\n", phases[p], static_cast<unsigned long long>(gaps));
        std::printf("%s_loop_late_over_window: %llu\n", phases[p], static_cast<unsigned long long>(late));
        std::printf("%s_flood_sent_per_s: %.0f\n", phases[p], static_cast<double>(fl.sent.load() - sent0) / seconds);
        std::printf("%s_slave_step_p50_us: %.2f\n", phases[p], pct(exec, 0.5));
        std::printf("%s_slave_step_p99_us: %.2f\n", phases[p], pct(exec, 0.99));
        std::printf("%s_slave_step_max_us: %.2f\n", phases[p], pct(exec, 1.0));
        std::printf("%s_slave_mac_checks_per_cycle: %.3f\n", phases[p],
                    static_cast<double>(slave.counters().mac_checks.load() - macs0) / static_cast<double>(cycles));
        std::printf("%s_slave_drops: %llu\n", phases[p], static_cast<unsigned long long>(slave.counters().total_drops() - drops0));
        std::printf("%s_link_up_at_end: %d\n", phases[p], slave.established() && master.established() ? 1 : 0);
    }
    fl.stop = true;
    if (th.joinable()) th.join();
    std::printf("flood_note: the flood comes from a foreign port; once the session is up the socket is connect()ed and the kernel drops it\n");
    return 0;
}

}  // namespace teleop::bench
