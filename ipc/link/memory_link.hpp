// In-memory datagram link for lockstep tests: two ends, each a Datagram, with seeded faults per
// direction (delay and jitter, independent loss, Gilbert-Elliott burst loss, reordering by extra
// delay, duplication, corruption) and injection of forged datagrams from any address. Virtual
// time: the test calls advance(now) once per tick; a datagram becomes receivable at its delivery
// time. Storage is fixed at construction, so sending and receiving never allocate.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "ipc/link/datagram.hpp"
#include "rt/time.hpp"

namespace teleop::link {

struct LinkFaults {
    rt::Nanos delay = 0;            // every datagram
    rt::Nanos jitter = 0;           // + uniform [0, jitter)
    double loss = 0;                // independent loss probability
    double burst_start = 0;         // probability per datagram of entering a loss burst
    double burst_end = 1;           // probability per datagram of leaving it (mean length 1/p)
    double reorder = 0;             // probability of an extra reorder_delay (overtaken by later ones)
    rt::Nanos reorder_delay = 3 * rt::kMillisecond;
    double duplicate = 0;           // probability of a second copy (delivered 0..jitter later)
    double corrupt = 0;             // probability of flipping one random bit
};

struct LinkFaultStats {
    std::uint64_t sent = 0, lost = 0, burst_lost = 0, reordered = 0, duplicated = 0, corrupted = 0,
                  delivered = 0, overflow = 0;
};

class MemoryLink {
public:
    static constexpr std::size_t kMaxDatagram = 512;

    MemoryLink(std::uint64_t seed, PeerAddr addr_a, PeerAddr addr_b, std::size_t capacity = 1024);

    Datagram& a() { return a_; }
    Datagram& b() { return b_; }
    void set_faults_a_to_b(const LinkFaults& f) { dir_[0].faults = f; }
    void set_faults_b_to_a(const LinkFaults& f) { dir_[1].faults = f; }
    void advance(rt::Nanos now) noexcept { now_ = now; }
    rt::Nanos now() const noexcept { return now_; }

    // A datagram that arrives at end b (to_b) or a from `from`, at now + delay, without faults.
    void inject(bool to_b, const std::uint8_t* data, std::size_t len, const PeerAddr& from,
                rt::Nanos delay = 0) noexcept;
    const LinkFaultStats& stats_a_to_b() const { return dir_[0].stats; }
    const LinkFaultStats& stats_b_to_a() const { return dir_[1].stats; }
    std::size_t in_flight() const noexcept;

private:
    struct Slot {
        bool used = false;
        bool to_b = false;
        rt::Nanos at = 0;
        std::uint64_t order = 0;
        std::size_t len = 0;
        PeerAddr from;
        std::uint8_t data[kMaxDatagram];
    };
    struct Direction {
        LinkFaults faults;
        LinkFaultStats stats;
        bool in_burst = false;
    };
    class End final : public Datagram {
    public:
        End(MemoryLink& link, bool is_a) : link_(link), is_a_(is_a) {}
        IoStatus send(const std::uint8_t* data, std::size_t len) noexcept override;
        IoStatus recv(std::uint8_t* buf, std::size_t cap, std::size_t* len, PeerAddr* from) noexcept override;
        // Virtual time: a datagram arrived at its delivery time, not at the poll that took it.
        rt::Nanos arrival_stamp(rt::Nanos) noexcept override { return arrival_; }

    private:
        MemoryLink& link_;
        bool is_a_;
        rt::Nanos arrival_ = 0;
    };

    double uniform() noexcept;
    bool chance(double p) noexcept { return p > 0 && uniform() < p; }
    bool enqueue(bool to_b, const std::uint8_t* data, std::size_t len, const PeerAddr& from,
                 rt::Nanos at, Direction* dir) noexcept;
    IoStatus send_from(bool from_a, const std::uint8_t* data, std::size_t len) noexcept;
    IoStatus recv_at(bool at_b, std::uint8_t* buf, std::size_t cap, std::size_t* len, PeerAddr* from,
                     rt::Nanos* arrival) noexcept;

    std::mt19937_64 rng_;
    PeerAddr addr_[2];
    Direction dir_[2];  // 0: a -> b, 1: b -> a
    std::vector<Slot> slots_;
    std::size_t used_end_ = 0;  // every used slot lies below it
    std::uint64_t order_ = 0;
    rt::Nanos now_ = 0;
    End a_, b_;
};

}  // namespace teleop::link
