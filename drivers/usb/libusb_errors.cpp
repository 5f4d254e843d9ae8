#include <libusb-1.0/libusb.h>

#include "drivers/usb/libusb_device.hpp"

namespace teleop::usb {

const char* libusb_error_text(int code) noexcept {
    switch (code) {
        case LIBUSB_SUCCESS: return "success";
        case LIBUSB_ERROR_IO: return "LIBUSB_ERROR_IO: input/output error on the USB bus (cable, hub or power problem; try another port or a powered hub)";
        case LIBUSB_ERROR_INVALID_PARAM: return "LIBUSB_ERROR_INVALID_PARAM: invalid parameter (a bug in the caller: endpoint, interface or buffer)";
        case LIBUSB_ERROR_ACCESS: return "LIBUSB_ERROR_ACCESS: permission denied (install the udev rule for 0403:cb48, e.g. MODE=\"0664\" GROUP=\"plugdev\", and add the user to plugdev)";
        case LIBUSB_ERROR_NO_DEVICE: return "LIBUSB_ERROR_NO_DEVICE: the device is gone (unplugged or powered off)";
        case LIBUSB_ERROR_NOT_FOUND: return "LIBUSB_ERROR_NOT_FOUND: entity not found (interface or endpoint missing, or a kernel driver could not be detached)";
        case LIBUSB_ERROR_BUSY: return "LIBUSB_ERROR_BUSY: resource busy (another program, e.g. a second teleopd or libnifalcon, has claimed the interface)";
        case LIBUSB_ERROR_TIMEOUT: return "LIBUSB_ERROR_TIMEOUT: operation timed out";
        case LIBUSB_ERROR_OVERFLOW: return "LIBUSB_ERROR_OVERFLOW: overflow (the device sent more data than the buffer holds)";
        case LIBUSB_ERROR_PIPE: return "LIBUSB_ERROR_PIPE: pipe error (endpoint stalled or control request refused)";
        case LIBUSB_ERROR_INTERRUPTED: return "LIBUSB_ERROR_INTERRUPTED: system call interrupted (a signal arrived; retry)";
        case LIBUSB_ERROR_NO_MEM: return "LIBUSB_ERROR_NO_MEM: out of memory in libusb";
        case LIBUSB_ERROR_NOT_SUPPORTED: return "LIBUSB_ERROR_NOT_SUPPORTED: operation not supported on this platform or by this driver";
        case LIBUSB_ERROR_OTHER: return "LIBUSB_ERROR_OTHER: unspecified libusb error";
        default: return nullptr;
    }
}

std::string libusb_error_message(int code) {
    const char* t = libusb_error_text(code);
    if (t != nullptr) return t;
    return "libusb error " + std::to_string(code) + " (" + libusb_error_name(code) + ")";
}

const char* libusb_transfer_status_message(int status) noexcept {
    switch (status) {
        case LIBUSB_TRANSFER_COMPLETED: return "transfer completed";
        case LIBUSB_TRANSFER_ERROR: return "transfer failed (bus error)";
        case LIBUSB_TRANSFER_TIMED_OUT: return "transfer timed out";
        case LIBUSB_TRANSFER_CANCELLED: return "transfer cancelled";
        case LIBUSB_TRANSFER_STALL: return "endpoint stalled";
        case LIBUSB_TRANSFER_NO_DEVICE: return "device disconnected";
        case LIBUSB_TRANSFER_OVERFLOW: return "device sent more data than requested";
        default: return "unknown transfer status";
    }
}

Status status_from_libusb_error(int code) noexcept {
    switch (code) {
        case LIBUSB_SUCCESS: return Status::ok;
        case LIBUSB_ERROR_TIMEOUT: return Status::timeout;
        case LIBUSB_ERROR_NO_DEVICE: return Status::disconnected;
        case LIBUSB_ERROR_PIPE: return Status::stall;
        case LIBUSB_ERROR_OVERFLOW: return Status::overflow;
        case LIBUSB_ERROR_INVALID_PARAM: return Status::invalid_argument;
        default: return Status::io_error;
    }
}

Status status_from_transfer_status(int status) noexcept {
    switch (status) {
        case LIBUSB_TRANSFER_COMPLETED: return Status::ok;
        case LIBUSB_TRANSFER_TIMED_OUT: return Status::timeout;
        case LIBUSB_TRANSFER_STALL: return Status::stall;
        case LIBUSB_TRANSFER_NO_DEVICE: return Status::disconnected;
        case LIBUSB_TRANSFER_OVERFLOW: return Status::overflow;
        default: return Status::io_error;
    }
}

}  // namespace teleop::usb
