// In-process CAN bus in virtual time. Nodes attach a port each; a frame is on the wire for its
// bit-time (worst-case or exact stuffing, see frame.hpp), arbitration picks the lowest id among the
// ports' queue heads (each port's queue is FIFO, like a Linux netdev), and delivery happens when
// the frame's last bit has passed. Busy time is accumulated, so bus load is measured, not guessed.
// Fault injection: drop, corrupt, delay, duplicate (by id/mask, probability, count) and bus-off per
// port. Deterministic: same seed and same calls, same result. No allocation after attach().
#pragma once

#include <cstdint>
#include <limits>

#include "drivers/can/bus.hpp"
#include "drivers/can/frame.hpp"
#include "rt/step.hpp"
#include "rt/time.hpp"

namespace teleop::can {

class EmuNode {
public:
    virtual ~EmuNode() = default;
    virtual void on_frame(const Frame& f, rt::Nanos at) noexcept = 0;
    virtual void on_timer(rt::Nanos /*at*/) noexcept {}
};

struct FaultRule {
    enum class Kind : std::uint8_t { kDrop, kCorrupt, kDelay, kDuplicate };
    Kind kind = Kind::kDrop;
    std::uint32_t id = 0;       // applies when (frame.id & mask) == (id & mask)
    std::uint32_t mask = 0;     // 0 = every frame
    double probability = 1.0;
    std::uint32_t max_count = 0;  // 0 = no limit
    rt::Nanos delay = 0;          // kDelay: extra delivery latency
    std::uint32_t applied = 0;    // how often it fired (written by the bus)
};

// One frame as the wire carried it: who sent it, when it was queued (its sender's send time, or a
// puck's reply latency later), when it won arbitration and when its last bit passed.
struct WireRecord {
    Frame f;
    int port;
    rt::Nanos ready_at, start, end;
};

// Sees every frame that goes on the wire, at its start (instrumentation: tests, bench-can).
class WireTap {
public:
    virtual ~WireTap() = default;
    virtual void on_wire(const WireRecord& r) noexcept = 0;
};

struct EmuBusStats {
    std::uint64_t frames = 0;         // frames that went on the wire
    std::uint64_t bits = 0;           // bit-times charged (the configured stuffing model)
    std::uint64_t worst_case_bits = 0;
    std::uint64_t exact_bits = 0;
    std::uint64_t dropped = 0, corrupted = 0, delayed = 0, duplicated = 0;
    std::uint64_t tx_queue_full = 0, delay_pool_full = 0, tx_rejected_bus_off = 0;
};

class EmuBus {
public:
    static constexpr int kMaxPorts = 16;
    static constexpr int kTxQueue = 64;
    static constexpr int kMaxFaults = 8;
    static constexpr int kDelayPool = 64;
    static constexpr rt::Nanos kNever = std::numeric_limits<rt::Nanos>::max();

    struct Config {
        std::int64_t bitrate = 1'000'000;
        bool worst_case_stuffing = true;  // false: charge each frame its exact stuffed length
        std::uint64_t seed = 1;
    };

    EmuBus();
    explicit EmuBus(Config cfg);
    EmuBus(const EmuBus&) = delete;
    EmuBus& operator=(const EmuBus&) = delete;

    // Start-up: returns the port id, or -1 when all kMaxPorts are taken.
    int attach(EmuNode& node) noexcept;

    // Queues f on `port`; it may start no earlier than ready_at (>= now).
    TxStatus transmit(int port, const Frame& f, rt::Nanos ready_at) noexcept;
    // One pending timer per port; a new call replaces the old one.
    void set_timer(int port, rt::Nanos at) noexcept;

    void advance_to(rt::Nanos t) noexcept;
    rt::Nanos now() const noexcept { return now_; }
    rt::Nanos next_event_time() const noexcept;

    // Fault injection (set-up, or between ticks in tests).
    bool add_fault(const FaultRule& r) noexcept;
    void clear_faults() noexcept { n_faults_ = 0; }
    const FaultRule& fault(int i) const noexcept { return faults_[i]; }
    void set_bus_off(int port, bool off) noexcept;
    bool bus_off(int port) const noexcept;
    int pending_tx(int port) const noexcept;

    const EmuBusStats& stats() const noexcept { return stats_; }
    // Wire time used up to t (t >= now), counting the in-flight frame's share.
    rt::Nanos busy_until(rt::Nanos t) const noexcept;
    rt::Nanos bit_time() const noexcept { return bit_ns_; }
    // Every frame put on the wire from now on goes to `tap` too (nullptr: none).
    void set_tap(WireTap* tap) noexcept { tap_ = tap; }

private:
    struct Queued {
        Frame f;
        rt::Nanos ready_at;
    };
    struct Port {
        EmuNode* node = nullptr;
        Queued q[kTxQueue];
        int head = 0, count = 0;
        rt::Nanos timer = kNever;
        bool off = false;
    };
    struct Delayed {
        Frame f;
        int from;
        rt::Nanos at;
    };

    bool fires(FaultRule& r, const Frame& f) noexcept;
    double uniform() noexcept;
    void deliver(const Frame& f, int from, rt::Nanos at) noexcept;
    void finish_transmission() noexcept;
    bool start_transmission() noexcept;

    Config cfg_;
    rt::Nanos bit_ns_;
    rt::Nanos now_ = 0;
    Port ports_[kMaxPorts];
    int n_ports_ = 0;
    FaultRule faults_[kMaxFaults];
    int n_faults_ = 0;
    Delayed delayed_[kDelayPool];
    int n_delayed_ = 0;
    // the frame on the wire
    bool busy_ = false;
    Frame wire_{};
    int wire_from_ = -1;
    rt::Nanos wire_start_ = 0, wire_end_ = 0;
    rt::Nanos busy_done_ = 0;  // busy time of completed frames
    std::uint64_t rng_;
    EmuBusStats stats_;
    WireTap* tap_ = nullptr;
};

// The emulated bus in a lockstep runner: stepping it to `now` runs every node on it (the emulated
// hand included) up to that time. Put it before the driver's step in the same tick.
class EmuBusStep final : public rt::Step {
public:
    explicit EmuBusStep(EmuBus& bus) : bus_(bus) {}
    void step(rt::Nanos now) noexcept override { bus_.advance_to(now); }

private:
    EmuBus& bus_;
};

// The bus's virtual time as an rt::Clock, for start-up code and tools.
class EmuBusClock final : public rt::Clock {
public:
    explicit EmuBusClock(const EmuBus& bus) : bus_(bus) {}
    rt::Nanos now() const override { return bus_.now(); }

private:
    const EmuBus& bus_;
};

}  // namespace teleop::can
