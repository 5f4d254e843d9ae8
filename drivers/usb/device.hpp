// The USB seam: the few operations the Falcon needs from a USB device (vendor control OUT, bulk
// OUT, bulk IN, disconnect), with absolute deadlines on the device's own time base. Two backends:
// libusb-1.0 (libusb_device.hpp) and an in-process emulated device (emulated_device.hpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "rt/time.hpp"

namespace teleop::usb {

// Hot-path result of a transfer. Start-up code turns it into a message with Device::last_error().
enum class Status : std::uint8_t {
    ok,
    timeout,           // deadline passed before the transfer completed
    disconnected,      // device unplugged (or powered off); every later call fails the same way
    stall,             // endpoint halted
    overflow,          // device sent more than the buffer holds
    io_error,          // any other transfer failure
    invalid_argument,  // caller error (bad endpoint, null buffer, closed handle)
};

const char* to_string(Status s) noexcept;

inline constexpr std::uint8_t kRequestTypeVendorOut = 0x40;  // vendor | device | host-to-device

class Device {
public:
    virtual ~Device() = default;

    // The time base deadlines refer to: CLOCK_MONOTONIC for real hardware, virtual time for an
    // emulated device (so start-up code can wait "1 s" in a test without sleeping).
    virtual rt::Nanos now() const noexcept = 0;

    // Control transfer without a data stage (every FTDI request the Falcon uses is one).
    virtual Status control_out(std::uint8_t request_type, std::uint8_t request, std::uint16_t value,
                               std::uint16_t index, rt::Nanos deadline) noexcept = 0;

    // Sends `length` bytes; `sent` says how many went out even on failure.
    virtual Status bulk_out(std::uint8_t endpoint, const std::uint8_t* data, std::size_t length,
                            std::size_t& sent, rt::Nanos deadline) noexcept = 0;

    // One IN transfer of at most `capacity` bytes (give at least the endpoint's packet size).
    virtual Status bulk_in(std::uint8_t endpoint, std::uint8_t* data, std::size_t capacity,
                           std::size_t& received, rt::Nanos deadline) noexcept = 0;

    virtual bool connected() const noexcept = 0;

    // What the last failed call did, in words (fixed buffer: safe to read on the hot path).
    virtual const char* last_error() const noexcept = 0;
};

// Opens (and, for retries, re-opens) one particular device. Start-up only.
class Opener {
public:
    virtual ~Opener() = default;
    // nullptr and a specific message in `error` on failure.
    virtual std::unique_ptr<Device> open(std::string& error) = 0;
};

}  // namespace teleop::usb
