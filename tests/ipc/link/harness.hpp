// Two endpoints over an in-memory link, ticked in lockstep, with taps that keep what each side
// sent so tests can replay, reflect and tamper with real packets.
#pragma once

#include <array>
#include <cstring>
#include <vector>

#include "ipc/link/endpoint.hpp"
#include "ipc/link/memory_link.hpp"

namespace teleop::link::test {

inline Key test_key(std::uint8_t fill) {
    std::array<std::uint8_t, kKeySize> raw{};
    raw.fill(fill);
    return Key(raw);
}

inline constexpr PeerAddr kMasterAddr{0x0A000001, 5001};  // 10.0.0.1
inline constexpr PeerAddr kSlaveAddr{0x0A000002, 5002};   // 10.0.0.2

// Records every datagram sent through it (up to a bound fixed at start-up).
class Tap final : public Datagram {
public:
    explicit Tap(Datagram& inner) : inner_(inner) { sent.reserve(4096); }
    IoStatus send(const std::uint8_t* d, std::size_t n) noexcept override {
        if (recording && sent.size() < sent.capacity()) {
            Bytes b{};
            std::memcpy(b.data(), d, n < b.size() ? n : b.size());
            sent.push_back(b);
        }
        return inner_.send(d, n);
    }
    IoStatus recv(std::uint8_t* b, std::size_t c, std::size_t* n, PeerAddr* f) noexcept override {
        return inner_.recv(b, c, n, f);
    }
    void lock_to_peer(const PeerAddr& p) noexcept override { inner_.lock_to_peer(p); }
    rt::Nanos stamp(rt::Nanos now) noexcept override { return inner_.stamp(now); }
    rt::Nanos arrival_stamp(rt::Nanos now) noexcept override { return inner_.arrival_stamp(now); }
    std::vector<Bytes> sent;
    bool recording = true;

private:
    Datagram& inner_;
};

struct Rig {
    explicit Rig(std::uint64_t seed = 1, EndpointConfig base = {})
        : link(seed, kMasterAddr, kSlaveAddr),
          master_tap(link.a()),
          slave_tap(link.b()),
          master(config(base, Role::kMaster, kSlaveAddr), test_key(0x5A), master_tap, NonceSource(seed * 2 + 1)),
          slave(config(base, Role::kSlave, kMasterAddr), test_key(0x5A), slave_tap, NonceSource(seed * 2 + 2)) {}

    static EndpointConfig config(EndpointConfig c, Role r, PeerAddr peer) {
        c.role = r;
        c.peer = peer;
        return c;
    }

    // One 1 ms cycle on both sides: receive, then send (master first, as the two boxes would in
    // any order). `command` is what the master sends this tick.
    void tick() {
        now += rt::kMillisecond;
        link.advance(now);
        md = master.poll(now);
        sd = slave.poll(now);
        command.finger[0] = static_cast<double>(ticks) * 1e-3;  // a target that grows every tick
        command.k_p = 1.0;
        command.command = CommandKind::kTargets;
        report.angle[0] = static_cast<double>(ticks);
        master.send(now, command);
        slave.send(now, report);
        ++ticks;
    }
    // Both directions lose everything (a cable pulled, a box killed) or nothing.
    void cut(bool on) {
        LinkFaults f;
        f.loss = on ? 1.0 : 0.0;
        link.set_faults_a_to_b(f);
        link.set_faults_b_to_a(f);
    }
    void run(int n) {
        for (int i = 0; i < n; ++i) tick();
    }

    MemoryLink link;
    Tap master_tap, slave_tap;
    Endpoint master, slave;
    rt::Nanos now = 0;
    std::uint64_t ticks = 0;
    MasterCommand command;
    SlaveReport report;
    SafetyDecision md, sd;
};

}  // namespace teleop::link::test
