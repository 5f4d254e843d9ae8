// A driver's view of the emulated bus: the Bus interface on one EmuBus port. receive() with a
// timeout runs the emulated bus (and every node on it) forward in virtual time, which is what lets
// start-up code with its waits run in virtual time; the 1 kHz tick polls (timeout 0) and leaves
// time to whoever drives the lockstep loop.
#pragma once

#include "drivers/can/bus.hpp"
#include "drivers/can/emu_bus.hpp"

namespace teleop::can {

class EmuPort final : public Bus, public EmuNode {
public:
    static constexpr int kRxQueue = 256;
    static constexpr int kMaxFilters = 8;

    explicit EmuPort(EmuBus& bus);

    // Acceptance filters like CAN_RAW_FILTER: a frame passes when (id & mask) == (want & mask)
    // for any filter, or `inverted` and for none. No filters = accept all.
    bool add_filter(std::uint32_t want, std::uint32_t mask, bool inverted = false) noexcept;

    TxStatus send(const Frame& f) noexcept override;
    RxStatus receive(Frame& f, rt::Nanos timeout) noexcept override;
    BusState state() const noexcept override;
    rt::Nanos now() const noexcept override { return bus_.now(); }
    const BusCounters& counters() const noexcept override { return counters_; }

    // Fault injection from the controller's side: bus-off, then (optionally) restart.
    void set_bus_off() noexcept;
    void restart() noexcept;
    void set_down(bool down) noexcept { down_ = down; }
    int port() const noexcept { return port_; }

    void on_frame(const Frame& f, rt::Nanos at) noexcept override;

private:
    struct Filter {
        std::uint32_t want, mask;
        bool inverted;
    };
    bool accepts(const Frame& f) const noexcept;

    EmuBus& bus_;
    int port_;
    Frame rx_[kRxQueue];
    int head_ = 0, count_ = 0;
    Filter filters_[kMaxFilters];
    int n_filters_ = 0;
    BusState state_ = BusState::kActive;
    bool down_ = false;
    BusCounters counters_;
};

}  // namespace teleop::can
