#include "drivers/can/fd_bridge.hpp"

#include <cstring>
#include <linux/can.h>
#include <sys/socket.h>

namespace teleop::can {

void FdBridge::on_frame(const Frame& f, rt::Nanos) noexcept {
    can_frame cf{};
    cf.can_id = f.id;
    cf.can_dlc = f.dlc;
    std::memcpy(cf.data, f.data, 8);
    (void)::send(fd_, &cf, sizeof cf, MSG_DONTWAIT | MSG_NOSIGNAL);
}

void FdBridge::pump() noexcept {
    can_frame cf{};
    while (::recv(fd_, &cf, sizeof cf, MSG_DONTWAIT) == static_cast<ssize_t>(sizeof cf)) {
        Frame f;
        f.id = cf.can_id;
        f.dlc = cf.can_dlc;
        std::memcpy(f.data, cf.data, 8);
        bus_.transmit(port_, f, bus_.now());
    }
}

}  // namespace teleop::can
