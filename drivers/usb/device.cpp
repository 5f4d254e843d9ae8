#include "drivers/usb/device.hpp"

namespace teleop::usb {

const char* to_string(Status s) noexcept {
    switch (s) {
        case Status::ok: return "ok";
        case Status::timeout: return "timeout";
        case Status::disconnected: return "device disconnected";
        case Status::stall: return "endpoint stalled";
        case Status::overflow: return "overflow (device sent more than requested)";
        case Status::io_error: return "I/O error";
        case Status::invalid_argument: return "invalid argument";
    }
    return "unknown status";
}

}  // namespace teleop::usb
