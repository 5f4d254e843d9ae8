#include "drivers/usb/emulated_device.hpp"

namespace teleop::usb {

EmulatedDevice::EmulatedDevice(EmulatedFunction& function) noexcept : function_(function) {
    function_.on_open();
}

EmulatedDevice::~EmulatedDevice() { function_.on_close(); }

rt::Nanos EmulatedDevice::now() const noexcept { return function_.now(); }

bool EmulatedDevice::connected() const noexcept { return function_.attached(); }

Status EmulatedDevice::fail(Status s, const char* what) noexcept {
    std::snprintf(error_, sizeof error_, "%s: %s", what, to_string(s));
    return s;
}

Status EmulatedDevice::control_out(std::uint8_t request_type, std::uint8_t request,
                                   std::uint16_t value, std::uint16_t index,
                                   rt::Nanos /*deadline*/) noexcept {
    if (!function_.attached()) return fail(Status::disconnected, "control transfer");
    if ((request_type & 0x80) != 0) return fail(Status::invalid_argument, "control_out with IN direction");
    const Status s = function_.on_control_out(request_type, request, value, index);
    return s == Status::ok ? s : fail(s, "control transfer");
}

Status EmulatedDevice::bulk_out(std::uint8_t endpoint, const std::uint8_t* data,
                                std::size_t length, std::size_t& sent,
                                rt::Nanos deadline) noexcept {
    sent = 0;
    if (!function_.attached()) return fail(Status::disconnected, "bulk OUT");
    if ((endpoint & 0x80) != 0 || (data == nullptr && length != 0))
        return fail(Status::invalid_argument, "bulk OUT");
    const Status s = function_.on_bulk_out(endpoint, data, length, deadline);
    if (s != Status::ok) return fail(s, "bulk OUT");
    sent = length;
    return s;
}

Status EmulatedDevice::bulk_in(std::uint8_t endpoint, std::uint8_t* data, std::size_t capacity,
                               std::size_t& received, rt::Nanos deadline) noexcept {
    received = 0;
    if (!function_.attached()) return fail(Status::disconnected, "bulk IN");
    if ((endpoint & 0x80) == 0 || data == nullptr || capacity == 0)
        return fail(Status::invalid_argument, "bulk IN");
    const Status s = function_.on_bulk_in(endpoint, data, capacity, received, deadline);
    if (s != Status::ok) return fail(s, "bulk IN");
    return s;
}

std::unique_ptr<Device> EmulatedOpener::open(std::string& error) {
    if (!function_.attached()) {
        error = "emulated USB device is unplugged (emulator detached); nothing to open";
        return nullptr;
    }
    ++opens_;
    return std::make_unique<EmulatedDevice>(function_);
}

}  // namespace teleop::usb
