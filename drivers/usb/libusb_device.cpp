#include "drivers/usb/libusb_device.hpp"

#include <libusb-1.0/libusb.h>

#include <cstdio>
#include <cstring>
#include <ctime>

namespace teleop::usb {
namespace {

rt::Nanos monotonic_now() noexcept {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<rt::Nanos>(ts.tv_sec) * rt::kSecond + ts.tv_nsec;
}

std::string id_text(const LibusbSelector& s) {
    char b[64];
    std::snprintf(b, sizeof b, "%04x:%04x", s.vendor_id, s.product_id);
    return b;
}

}  // namespace

std::unique_ptr<LibusbDevice> LibusbDevice::open(const LibusbSelector& sel, std::string& error) {
    std::unique_ptr<LibusbDevice> d(new LibusbDevice());
    d->sel_ = sel;
    int rc = libusb_init(&d->ctx_);
    if (rc != 0) {
        d->ctx_ = nullptr;
        error = "libusb_init failed: " + libusb_error_message(rc) + " (is /dev/bus/usb available?)";
        return nullptr;
    }
    libusb_device** list = nullptr;
    const ssize_t n = libusb_get_device_list(d->ctx_, &list);
    if (n < 0) {
        error = "cannot list USB devices: " + libusb_error_message(static_cast<int>(n));
        return nullptr;
    }
    int matches = 0;
    std::string serials;
    std::string open_error;
    for (ssize_t i = 0; i < n && d->handle_ == nullptr; ++i) {
        libusb_device_descriptor desc{};
        if (libusb_get_device_descriptor(list[i], &desc) != 0) continue;
        if (desc.idVendor != sel.vendor_id || desc.idProduct != sel.product_id) continue;
        const int this_index = matches++;
        if (sel.serial.empty() && this_index != sel.index) continue;
        libusb_device_handle* h = nullptr;
        rc = libusb_open(list[i], &h);
        if (rc != 0) {
            open_error = "cannot open " + id_text(sel) + " #" + std::to_string(this_index) + ": " + libusb_error_message(rc);
            continue;
        }
        if (!sel.serial.empty()) {
            unsigned char s[128] = {};
            const int len = desc.iSerialNumber == 0
                                ? 0
                                : libusb_get_string_descriptor_ascii(h, desc.iSerialNumber, s, sizeof s - 1);
            const std::string got = len > 0 ? std::string(reinterpret_cast<char*>(s), static_cast<std::size_t>(len)) : "";
            if (got != sel.serial) {
                serials += (serials.empty() ? "" : ", ") + (got.empty() ? std::string("(none)") : got);
                libusb_close(h);
                continue;
            }
        }
        d->handle_ = h;
    }
    libusb_free_device_list(list, 1);
    if (d->handle_ == nullptr) {
        if (!open_error.empty()) error = open_error;
        else if (matches == 0)
            error = "no Novint Falcon (" + id_text(sel) + ") on the USB bus: check the cable, the power supply and `lsusb`";
        else if (!sel.serial.empty())
            error = "no " + id_text(sel) + " with serial '" + sel.serial + "' (found: " + serials + ")";
        else
            error = "Falcon index " + std::to_string(sel.index) + " requested but only " + std::to_string(matches) +
                    " " + id_text(sel) + " device(s) present";
        return nullptr;
    }
    rc = libusb_set_auto_detach_kernel_driver(d->handle_, 1);
    if (rc != 0 && rc != LIBUSB_ERROR_NOT_SUPPORTED) {
        error = "cannot enable kernel-driver auto-detach on " + id_text(sel) + ": " + libusb_error_message(rc);
        return nullptr;
    }
    rc = libusb_claim_interface(d->handle_, sel.interface_number);
    if (rc != 0) {
        error = "cannot claim interface " + std::to_string(sel.interface_number) + " of " + id_text(sel) + ": " +
                libusb_error_message(rc);
        return nullptr;
    }
    d->claimed_ = true;
    d->in_ = libusb_alloc_transfer(0);
    d->out_ = libusb_alloc_transfer(0);
    d->in_buf_ = new unsigned char[sel.in_packet];
    d->out_buf_ = new unsigned char[sel.out_buffer];
    if (d->in_ == nullptr || d->out_ == nullptr) {
        error = "libusb_alloc_transfer failed: out of memory";
        return nullptr;
    }
    libusb_fill_bulk_transfer(d->in_, d->handle_, sel.in_endpoint, d->in_buf_, static_cast<int>(sel.in_packet),
                              &LibusbDevice::on_in_complete, d.get(), 0);
    libusb_fill_bulk_transfer(d->out_, d->handle_, sel.out_endpoint, d->out_buf_, 0,
                              &LibusbDevice::on_out_complete, d.get(), 0);
    return d;
}

namespace {
// Cancels a transfer still in flight and waits (bounded) for libusb to give it back.
bool retire(libusb_context* ctx, libusb_transfer* t, bool in_flight, int* done) {
    if (t == nullptr) return true;
    if (in_flight && *done == 0) {
        libusb_cancel_transfer(t);
        for (int i = 0; i < 100 && *done == 0; ++i) {
            timeval tv{0, 10000};
            libusb_handle_events_timeout_completed(ctx, &tv, done);
        }
    }
    return !in_flight || *done != 0;
}
}  // namespace

LibusbDevice::~LibusbDevice() {
    // A transfer libusb still owns is leaked rather than freed under its feet (and then its
    // buffer must stay too).
    const bool in_free = retire(ctx_, in_, in_flight_, &in_done_);
    const bool out_free = retire(ctx_, out_, out_in_flight_, &out_done_);
    if (in_ != nullptr && in_free) libusb_free_transfer(in_);
    if (out_ != nullptr && out_free) libusb_free_transfer(out_);
    if (in_free) delete[] in_buf_;
    if (out_free) delete[] out_buf_;
    if (handle_ != nullptr) {
        if (claimed_) libusb_release_interface(handle_, sel_.interface_number);
        libusb_close(handle_);
    }
    if (ctx_ != nullptr) libusb_exit(ctx_);
}

void LibusbDevice::on_in_complete(libusb_transfer* t) {
    static_cast<LibusbDevice*>(t->user_data)->in_done_ = 1;
}

void LibusbDevice::on_out_complete(libusb_transfer* t) {
    static_cast<LibusbDevice*>(t->user_data)->out_done_ = 1;
}

bool LibusbDevice::wait(int* flag, rt::Nanos deadline, Status& error) noexcept {
    error = Status::ok;
    while (*flag == 0) {
        const rt::Nanos left = deadline - monotonic_now();
        if (left <= 0) return false;
        timeval tv{static_cast<time_t>(left / rt::kSecond), static_cast<suseconds_t>((left % rt::kSecond) / 1000)};
        const int rc = libusb_handle_events_timeout_completed(ctx_, &tv, flag);
        if (rc != 0 && rc != LIBUSB_ERROR_INTERRUPTED) {
            error = fail_code(rc, "USB event handling");
            return false;
        }
    }
    return true;
}

rt::Nanos LibusbDevice::now() const noexcept { return monotonic_now(); }

unsigned LibusbDevice::timeout_ms(rt::Nanos deadline) const noexcept {
    const rt::Nanos left = deadline - monotonic_now();
    if (left <= rt::kMillisecond) return 1;  // libusb's unit; 0 would mean "wait forever"
    return static_cast<unsigned>((left + rt::kMillisecond - 1) / rt::kMillisecond);
}

Status LibusbDevice::fail_code(int code, const char* what) noexcept {
    const Status s = status_from_libusb_error(code);
    if (s == Status::disconnected) connected_ = false;
    const char* text = libusb_error_text(code);
    if (text != nullptr) std::snprintf(error_, sizeof error_, "%s: %s", what, text);
    else std::snprintf(error_, sizeof error_, "%s: libusb error %d", what, code);
    return s;
}

Status LibusbDevice::fail_transfer(int status, const char* what) noexcept {
    const Status s = status_from_transfer_status(status);
    if (s == Status::disconnected) connected_ = false;
    std::snprintf(error_, sizeof error_, "%s: %s", what, libusb_transfer_status_message(status));
    return s;
}

Status LibusbDevice::control_out(std::uint8_t request_type, std::uint8_t request, std::uint16_t value,
                                 std::uint16_t index, rt::Nanos deadline) noexcept {
    if (!connected_) return fail_code(LIBUSB_ERROR_NO_DEVICE, "control transfer");
    const int rc = libusb_control_transfer(handle_, request_type, request, value, index, nullptr, 0, timeout_ms(deadline));
    return rc < 0 ? fail_code(rc, "control transfer") : Status::ok;
}

Status LibusbDevice::bulk_out(std::uint8_t endpoint, const std::uint8_t* data, std::size_t length,
                              std::size_t& sent, rt::Nanos deadline) noexcept {
    sent = 0;
    if (!connected_) return fail_code(LIBUSB_ERROR_NO_DEVICE, "bulk OUT");
    if (endpoint != sel_.out_endpoint || (data == nullptr && length != 0))
        return fail_code(LIBUSB_ERROR_INVALID_PARAM, "bulk OUT");
    Status err = Status::ok;
    if (out_in_flight_) {  // an earlier write that timed out: it goes first
        if (!wait(&out_done_, deadline, err)) return err == Status::ok ? Status::timeout : err;
        out_in_flight_ = false;
    }
    while (sent < length) {
        const std::size_t n = length - sent < sel_.out_buffer ? length - sent : sel_.out_buffer;
        std::memcpy(out_buf_, data + sent, n);
        out_->length = static_cast<int>(n);
        out_done_ = 0;
        const int rc = libusb_submit_transfer(out_);
        if (rc != 0) return fail_code(rc, "bulk OUT submit");
        out_in_flight_ = true;
        if (!wait(&out_done_, deadline, err)) return err == Status::ok ? Status::timeout : err;
        out_in_flight_ = false;
        if (out_->status != LIBUSB_TRANSFER_COMPLETED) return fail_transfer(out_->status, "bulk OUT");
        sent += static_cast<std::size_t>(out_->actual_length);
        if (out_->actual_length == 0) return fail_code(LIBUSB_ERROR_IO, "bulk OUT (nothing accepted)");
    }
    return Status::ok;
}

Status LibusbDevice::bulk_in(std::uint8_t endpoint, std::uint8_t* data, std::size_t capacity,
                             std::size_t& received, rt::Nanos deadline) noexcept {
    received = 0;
    if (!connected_) return fail_code(LIBUSB_ERROR_NO_DEVICE, "bulk IN");
    if (endpoint != sel_.in_endpoint || data == nullptr) return fail_code(LIBUSB_ERROR_INVALID_PARAM, "bulk IN");
    if (!in_flight_) {
        in_done_ = 0;
        const int rc = libusb_submit_transfer(in_);
        if (rc != 0) return fail_code(rc, "bulk IN submit");
        in_flight_ = true;
    }
    Status err = Status::ok;
    if (!wait(&in_done_, deadline, err)) return err == Status::ok ? Status::timeout : err;  // stays queued
    in_flight_ = false;
    if (in_->status != LIBUSB_TRANSFER_COMPLETED) return fail_transfer(in_->status, "bulk IN");
    const std::size_t n = static_cast<std::size_t>(in_->actual_length);
    if (n > capacity) return fail_code(LIBUSB_ERROR_OVERFLOW, "bulk IN");
    std::memcpy(data, in_buf_, n);
    received = n;
    return Status::ok;
}

std::unique_ptr<Device> LibusbOpener::open(std::string& error) {
    return LibusbDevice::open(sel_, error);
}

}  // namespace teleop::usb
