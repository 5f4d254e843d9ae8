// libusb-1.0 backend of the USB seam. Opening finds the device by vendor/product and either its
// index among matches or its serial string, auto-detaches a kernel driver, claims the interface.
// Bulk IN keeps one 64-byte asynchronous transfer in flight (allocated once at open, as the FTDI
// needs whole packets) and pumps libusb events until it completes or the deadline passes, so a
// read that times out costs nothing: the transfer stays queued and the next read picks it up.
// Bulk OUT uses one transfer allocated at open too (libusb's synchronous call would allocate a
// transfer per write); an OUT that times out stays queued and the next write first waits for it.
// Every libusb error becomes a specific message; LIBUSB_ERROR_NO_DEVICE becomes a disconnect.
#pragma once

#include <cstdint>
#include <string>

#include "drivers/usb/device.hpp"

struct libusb_context;
struct libusb_device_handle;
struct libusb_transfer;

namespace teleop::usb {

struct LibusbSelector {
    std::uint16_t vendor_id = 0x0403;   // FTDI
    std::uint16_t product_id = 0xCB48;  // Novint Falcon
    int index = 0;                      // n-th match (ignored when serial is set)
    std::string serial;                 // match the iSerialNumber string instead
    int interface_number = 0;
    std::uint8_t in_endpoint = 0x81;
    std::size_t in_packet = 64;
    std::uint8_t out_endpoint = 0x02;
    std::size_t out_buffer = 512;  // bytes per OUT transfer (longer writes go in pieces)
};

// Message for a libusb_error code, with what usually causes it and what to do.
std::string libusb_error_message(int code);
// The same as a static string (nullptr for a code libusb does not define): for the hot path.
const char* libusb_error_text(int code) noexcept;
// Message for a libusb_transfer_status.
const char* libusb_transfer_status_message(int status) noexcept;
Status status_from_libusb_error(int code) noexcept;
Status status_from_transfer_status(int status) noexcept;

class LibusbDevice final : public Device {
public:
    // Start-up: nullptr and a message in `error` on failure.
    static std::unique_ptr<LibusbDevice> open(const LibusbSelector& sel, std::string& error);
    ~LibusbDevice() override;
    LibusbDevice(const LibusbDevice&) = delete;
    LibusbDevice& operator=(const LibusbDevice&) = delete;

    rt::Nanos now() const noexcept override;
    Status control_out(std::uint8_t request_type, std::uint8_t request, std::uint16_t value,
                       std::uint16_t index, rt::Nanos deadline) noexcept override;
    Status bulk_out(std::uint8_t endpoint, const std::uint8_t* data, std::size_t length,
                    std::size_t& sent, rt::Nanos deadline) noexcept override;
    Status bulk_in(std::uint8_t endpoint, std::uint8_t* data, std::size_t capacity,
                   std::size_t& received, rt::Nanos deadline) noexcept override;
    bool connected() const noexcept override { return connected_; }
    const char* last_error() const noexcept override { return error_; }

private:
    LibusbDevice() = default;
    static void on_in_complete(libusb_transfer* t);
    static void on_out_complete(libusb_transfer* t);
    // Pumps events until *flag is set or the deadline passes; false on timeout.
    bool wait(int* flag, rt::Nanos deadline, Status& error) noexcept;
    unsigned timeout_ms(rt::Nanos deadline) const noexcept;
    Status fail_code(int code, const char* what) noexcept;
    Status fail_transfer(int status, const char* what) noexcept;

    libusb_context* ctx_ = nullptr;
    libusb_device_handle* handle_ = nullptr;
    libusb_transfer* in_ = nullptr;
    unsigned char* in_buf_ = nullptr;
    LibusbSelector sel_;
    bool claimed_ = false;
    bool in_flight_ = false;
    int in_done_ = 0;  // set by the completion callback
    libusb_transfer* out_ = nullptr;
    unsigned char* out_buf_ = nullptr;
    bool out_in_flight_ = false;
    int out_done_ = 0;
    bool connected_ = true;
    char error_[200] = "";
};

class LibusbOpener final : public Opener {
public:
    explicit LibusbOpener(LibusbSelector sel) : sel_(std::move(sel)) {}
    std::unique_ptr<Device> open(std::string& error) override;

private:
    LibusbSelector sel_;
};

}  // namespace teleop::usb
