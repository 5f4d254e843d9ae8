// The CAN bus seam: send a frame, receive one with a deadline, report the controller's state.
// Two backends: SocketCAN (socketcan.hpp) and the in-process emulated bus (emu_bus.hpp).
#pragma once

#include <cstdint>

#include "drivers/can/frame.hpp"
#include "rt/time.hpp"

namespace teleop::can {

enum class BusState : std::uint8_t {
    kActive,        // error-active, frames flow
    kErrorWarning,  // error counters >= 96
    kErrorPassive,  // error counters >= 128
    kBusOff,        // controller left the bus (TEC > 255); needs a restart
    kRestarted,     // controller came back after bus-off; frames flow again
    kDown,          // interface administratively down or gone
};

enum class TxStatus : std::uint8_t { kOk, kQueueFull, kBusOff, kDown, kError };
enum class RxStatus : std::uint8_t { kFrame, kTimeout, kBusOff, kDown, kError };

// One sentence per state, written for the operator who has to fix it.
const char* describe(BusState s) noexcept;
const char* to_string(TxStatus s) noexcept;
const char* to_string(RxStatus s) noexcept;

// Plain counters the telemetry publishes.
struct BusCounters {
    std::uint64_t tx_frames = 0;
    std::uint64_t tx_queue_full = 0;
    std::uint64_t tx_errors = 0;
    std::uint64_t rx_frames = 0;
    std::uint64_t rx_error_frames = 0;
    std::uint64_t rx_malformed = 0;  // short reads, bad DLC
    std::uint64_t rx_filtered = 0;   // frames not for us
    std::uint64_t rx_overflow = 0;   // receive queue full, frame lost
    std::uint64_t bus_off_events = 0;
    std::uint64_t restarts = 0;
};

class Bus {
public:
    virtual ~Bus() = default;
    // Non-blocking: queues the frame or says why not.
    virtual TxStatus send(const Frame& f) noexcept = 0;
    // Waits at most `timeout` (0 = poll) for a data frame. Error frames are consumed here and show
    // up in state() and the counters, never as a returned frame.
    virtual RxStatus receive(Frame& f, rt::Nanos timeout) noexcept = 0;
    virtual BusState state() const noexcept = 0;
    // The bus's own time line: CLOCK_MONOTONIC for SocketCAN, virtual time for the emulated bus.
    virtual rt::Nanos now() const noexcept = 0;
    virtual const BusCounters& counters() const noexcept = 0;
};

}  // namespace teleop::can
