// In-process USB backend: a usb::Device whose other end is a C++ object (a device emulator)
// instead of a cable. The host-side rules live here (closed handle, unplugged device, endpoint
// direction, buffer checks) so every emulator gets them the same way; the emulator only speaks
// its protocol through EmulatedFunction.
#pragma once

#include <cstdio>

#include "drivers/usb/device.hpp"

namespace teleop::usb {

// The device side. Calls arrive in the order the host issues them; the function owns its
// virtual time and advances it as a real device would take time (wire time, latency timers).
class EmulatedFunction {
public:
    virtual ~EmulatedFunction() = default;
    virtual rt::Nanos now() const noexcept = 0;
    virtual bool attached() const noexcept = 0;  // false once unplugged or powered off
    virtual Status on_control_out(std::uint8_t request_type, std::uint8_t request,
                                  std::uint16_t value, std::uint16_t index) noexcept = 0;
    virtual Status on_bulk_out(std::uint8_t endpoint, const std::uint8_t* data,
                               std::size_t length, rt::Nanos deadline) noexcept = 0;
    virtual Status on_bulk_in(std::uint8_t endpoint, std::uint8_t* data, std::size_t capacity,
                              std::size_t& received, rt::Nanos deadline) noexcept = 0;
    // Host opened / closed a handle (an emulator may count re-opens).
    virtual void on_open() noexcept {}
    virtual void on_close() noexcept {}
};

class EmulatedDevice final : public Device {
public:
    explicit EmulatedDevice(EmulatedFunction& function) noexcept;
    ~EmulatedDevice() override;
    EmulatedDevice(const EmulatedDevice&) = delete;
    EmulatedDevice& operator=(const EmulatedDevice&) = delete;

    rt::Nanos now() const noexcept override;
    Status control_out(std::uint8_t request_type, std::uint8_t request, std::uint16_t value,
                       std::uint16_t index, rt::Nanos deadline) noexcept override;
    Status bulk_out(std::uint8_t endpoint, const std::uint8_t* data, std::size_t length,
                    std::size_t& sent, rt::Nanos deadline) noexcept override;
    Status bulk_in(std::uint8_t endpoint, std::uint8_t* data, std::size_t capacity,
                   std::size_t& received, rt::Nanos deadline) noexcept override;
    bool connected() const noexcept override;
    const char* last_error() const noexcept override { return error_; }

private:
    Status fail(Status s, const char* what) noexcept;
    EmulatedFunction& function_;
    char error_[160] = "";
};

// Opens EmulatedDevice handles on one function (re-opening keeps the function's state, as
// closing and re-opening a real handle keeps the device's).
class EmulatedOpener final : public Opener {
public:
    explicit EmulatedOpener(EmulatedFunction& function) noexcept : function_(function) {}
    std::unique_ptr<Device> open(std::string& error) override;
    int opens() const noexcept { return opens_; }

private:
    EmulatedFunction& function_;
    int opens_ = 0;
};

}  // namespace teleop::usb
