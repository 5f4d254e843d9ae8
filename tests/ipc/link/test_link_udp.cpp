// The link over real loopback UDP sockets: handshake, data in order, drops the kernel shows us
// (other sources, oversize datagrams from the peer's own socket), loss when the peer goes away.
#include <arpa/inet.h>
#include <memory>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "ipc/link/endpoint.hpp"
#include "ipc/link/udp.hpp"
#include "tests/ipc/link/harness.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/alloc_interpose.hpp"
// cmocka.h defines fail() as a macro: include it after the standard headers.
#include "tests/support/cmocka.hpp"

using namespace teleop::link;
using namespace teleop::link::test;
using teleop::rt::kMillisecond;

namespace {

constexpr PeerAddr kLoopbackAny{0x7F000001, 0};

struct UdpRig {
    UdpRig() {
        std::string err;
        if (!mu.open(kLoopbackAny, {}, &err) || !su.open(kLoopbackAny, {}, &err)) fail_msg("%s", err.c_str());
        mu.set_peer(su.local());
        su.set_peer(mu.local());
        EndpointConfig c;
        c.role = Role::kMaster;
        c.peer = su.local();
        master = std::make_unique<Endpoint>(c, test_key(3), mu, NonceSource(1));
        c.role = Role::kSlave;
        c.peer = mu.local();
        slave = std::make_unique<Endpoint>(c, test_key(3), su, NonceSource(2));
    }
    // Virtual 1 ms ticks; a short real pause lets loopback delivery finish between them.
    void tick(bool master_alive = true) {
        now += kMillisecond;
        ::usleep(100);
        if (master_alive) md = master->poll(now);
        sd = slave->poll(now);
        MasterCommand c;
        c.finger[0] = static_cast<double>(++n);
        c.k_p = 2.0;
        if (master_alive) master->send(now, c);
        slave->send(now, SlaveReport{});
    }
    UdpDatagram mu, su;
    std::unique_ptr<Endpoint> master, slave;
    teleop::rt::Nanos now = 0;
    std::uint64_t n = 0;
    SafetyDecision md, sd;
};

void send_from(int fd, const PeerAddr& to, const void* data, std::size_t len) {
    sockaddr_in s{};
    s.sin_family = AF_INET;
    s.sin_addr.s_addr = htonl(to.ip);
    s.sin_port = htons(to.port);
    if (::sendto(fd, data, len, 0, reinterpret_cast<sockaddr*>(&s), sizeof s) != static_cast<ssize_t>(len))
        fail_msg("sendto failed");
}

}  // namespace

static void handshake_and_ordered_data(void**) {
    UdpRig r;
    double last = 0;
    std::uint64_t applied = 0;
    for (int i = 0; i < 300; ++i) {
        r.tick();
        if (r.slave->fresh()) {
            assert_true(r.slave->command().finger[0] > last);
            last = r.slave->command().finger[0];
            ++applied;
        }
    }
    assert_int_equal(r.sd.state, LinkState::kUp);
    assert_int_equal(r.md.state, LinkState::kUp);
    assert_int_equal(r.slave->epoch(), 1);
    assert_true(applied > 250);
    assert_true(r.slave->command().k_p == 2.0);
    assert_true(r.master->supervision().rtt().count() > 250);
    assert_int_equal(r.slave->counters().total_drops(), 0);
}

static void other_sources_and_oversize_are_dropped(void**) {
    UdpRig r;
    UdpDatagram intruder;
    std::string err;
    assert_true(intruder.open(kLoopbackAny, r.su.local(), &err));
    Bytes junk{};
    junk[0] = 0x54;
    intruder.send(junk.data(), junk.size());  // before any session: seen and counted
    for (int i = 0; i < 50; ++i) r.tick();
    assert_int_equal(r.slave->counters().drops(DropReason::kWrongPeer), 1);
    assert_true(r.su.locked() && r.mu.locked());  // the session is up: connect()ed to the peer
    intruder.send(junk.data(), junk.size());      // now dropped by the kernel, unseen
    std::uint8_t big[600] = {};
    send_from(r.mu.fd(), r.su.local(), big, sizeof big);  // from the master's own address
    send_from(r.mu.fd(), r.su.local(), big, 3);
    for (int i = 0; i < 5; ++i) r.tick();
    assert_int_equal(r.slave->counters().drops(DropReason::kWrongPeer), 1);
    assert_int_equal(r.slave->counters().drops(DropReason::kMalformed), 2);
    assert_int_equal(r.sd.state, LinkState::kUp);
}

// A flood from a foreign port, carrying the live session id, pre-loaded into the slave's socket
// ahead of the master's real packet: the real one is applied in the very next poll, and the junk
// costs no tag check (the kernel drops it: the socket is connect()ed to the peer).
static void foreign_flood_never_reaches_the_link(void**) {
    UdpRig r;
    for (int i = 0; i < 50; ++i) r.tick();
    assert_int_equal(r.sd.state, LinkState::kUp);
    r.tick(false);  // the slave takes in what the master sent; nothing is in flight now
    UdpDatagram intruder;
    std::string err;
    assert_true(intruder.open(kLoopbackAny, r.su.local(), &err));
    Packet pk;
    pk.header.kind = Kind::kData;
    pk.header.role = Role::kMaster;
    pk.header.session = r.slave->session_id();
    Bytes junk{};
    for (int i = 0; i < 5000; ++i) {
        pk.header.seq = r.slave->peer_seq() + 1 + static_cast<std::uint64_t>(i % 50);
        encode(pk, junk);
        junk[kSignedSize] = static_cast<std::uint8_t>(i);
        intruder.send(junk.data(), junk.size());
    }
    const std::uint64_t macs = r.slave->counters().mac_checks.load();
    const std::uint64_t drops = r.slave->counters().total_drops();
    MasterCommand c;
    c.finger[0] = 12345.0;
    r.master->send(r.now, c);
    pollfd pfd{r.su.fd(), POLLIN, 0};
    assert_int_equal(::poll(&pfd, 1, 2000), 1);  // the real one has arrived (readiness, no sleep)
    r.now += kMillisecond;
    r.sd = r.slave->poll(r.now);
    assert_true(r.slave->fresh());
    assert_true(r.slave->command().finger[0] == 12345.0);
    assert_int_equal(r.slave->counters().mac_checks.load() - macs, 1);
    assert_int_equal(r.slave->counters().total_drops() - drops, 0);
}

static void peer_gone_is_lost(void**) {
    UdpRig r;
    for (int i = 0; i < 50; ++i) r.tick();
    int lost_after = -1;
    for (int i = 1; i <= 40 && lost_after < 0; ++i) {
        r.tick(false);
        if (r.sd.state == LinkState::kLost) lost_after = i;
    }
    // 20 empty cycles after the last packet; loopback normally delivers within the tick, a loaded
    // machine may deliver the last one a tick or two late, which can only delay the verdict.
    assert_true(lost_after >= 20 && lost_after <= 24);
    assert_false(r.sd.follow);
    for (int i = 0; i < 40; ++i) r.tick();  // master back: only through a new handshake
    assert_int_equal(r.sd.state, LinkState::kUp);
    assert_int_equal(r.slave->epoch(), 2);
}

// poll + send over real sockets, hellos, data and drops included, never touch the heap.
static void udp_hot_path_does_not_allocate(void**) {
    const char* why = nullptr;
    if (!teleop::test::alloc_counter_start(&why)) fail_msg("allocation counter unavailable: %s", why);
    UdpRig r;
    for (int i = 0; i < 20; ++i) r.tick();
    std::uint8_t junk[300] = {};
    const auto before = teleop::test::alloc_counts();
    for (int i = 0; i < 200; ++i) {
        if (i % 10 == 0) send_from(r.mu.fd(), r.su.local(), junk, sizeof junk);  // counted drops too
        r.tick();
    }
    const auto after = teleop::test::alloc_counts();
    assert_int_equal(after.allocations - before.allocations, 0);
    assert_int_equal(r.sd.state, LinkState::kUp);
    assert_int_equal(r.slave->counters().drops(DropReason::kMalformed), 20);
}

static void bind_errors_are_specific(void**) {
    UdpDatagram a, b;
    std::string err;
    assert_true(a.open(kLoopbackAny, {}, &err));
    assert_false(b.open(a.local(), {}, &err));
    assert_true(err.find("cannot bind 127.0.0.1:") != std::string::npos);
    assert_true(err.find("Address already in use") != std::string::npos);
    PeerAddr p;
    assert_false(parse_ipv4("10.0.0.256", 1, &p, &err));
    assert_true(err.find("not an IPv4 address") != std::string::npos);
    assert_true(parse_ipv4("10.0.0.2", 7000, &p, &err));
    assert_string_equal(to_string(p).c_str(), "10.0.0.2:7000");
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(handshake_and_ordered_data),
        cmocka_unit_test(other_sources_and_oversize_are_dropped),
        cmocka_unit_test(foreign_flood_never_reaches_the_link),
        cmocka_unit_test(peer_gone_is_lost),
        cmocka_unit_test(udp_hot_path_does_not_allocate),
        cmocka_unit_test(bind_errors_are_specific),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
