// The emulated bus reachable through a file descriptor: the far end of a
// socketpair(AF_UNIX, SOCK_SEQPACKET) that carries struct can_frame, attached to an EmuBus as one
// node. The SocketCAN backend built from the other end (SocketCanBus::from_fd) then runs its real
// read/write/poll and framing paths against the emulated hand, on a kernel without CAN.
#pragma once

#include "drivers/can/emu_bus.hpp"

namespace teleop::can {

class FdBridge final : public EmuNode {
public:
    FdBridge(EmuBus& bus, int fd) noexcept : bus_(bus), fd_(fd), port_(bus.attach(*this)) {}
    // Frames on the bus go out through the fd (a full socket drops them, as a full netdev would).
    void on_frame(const Frame& f, rt::Nanos at) noexcept override;
    // Frames written to the other end go onto the bus now; call before advancing the bus.
    void pump() noexcept;

private:
    EmuBus& bus_;
    int fd_;
    int port_;
};

}  // namespace teleop::can
