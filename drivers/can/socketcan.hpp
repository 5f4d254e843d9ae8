// SocketCAN backend: CAN_RAW, non-blocking, kernel receive filters that pass the hand pucks'
// replies only (group bit set, FROM 11..14), error frames enabled (CAN_RAW_ERR_FILTER) and turned
// into distinct states: bus-off, restarted, error-passive/warning, interface down. Also built from
// an existing fd carrying struct can_frame records, which is how the tests drive its read, write,
// poll and framing paths through socketpair(AF_UNIX, SOCK_SEQPACKET); the same acceptance filter
// is applied in software so both paths behave alike.
#pragma once

#include <memory>
#include <string>

#include "drivers/can/bus.hpp"

namespace teleop::can {

class SocketCanBus final : public Bus {
public:
    // Start-up: opens `ifname` (e.g. "can0"); nullptr and a message naming the fix on failure.
    static std::unique_ptr<SocketCanBus> open(const std::string& ifname, std::string* err);
    // Takes ownership of fd; sets it non-blocking.
    static std::unique_ptr<SocketCanBus> from_fd(int fd, std::string* err);
    ~SocketCanBus() override;
    SocketCanBus(const SocketCanBus&) = delete;
    SocketCanBus& operator=(const SocketCanBus&) = delete;

    TxStatus send(const Frame& f) noexcept override;
    RxStatus receive(Frame& f, rt::Nanos timeout) noexcept override;
    BusState state() const noexcept override { return state_; }
    rt::Nanos now() const noexcept override;
    const BusCounters& counters() const noexcept override { return counters_; }

    // Hand replies only (default on); off passes every frame (a bus monitor, the CAN log tool).
    void set_hand_filter(bool on) noexcept { hand_filter_ = on; }

private:
    explicit SocketCanBus(int fd) : fd_(fd) {}
    void on_error_frame(const Frame& f) noexcept;
    bool accepts(const Frame& f) const noexcept;

    int fd_;
    bool hand_filter_ = true;
    BusState state_ = BusState::kActive;
    BusCounters counters_;
};

}  // namespace teleop::can
