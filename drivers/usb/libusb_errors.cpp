#include <libusb-1.0/libusb.h>

#include "drivers/usb/libusb_device.hpp"

namespace teleop::usb {

std::string libusb_error_message(int code) {
    const std::string name = libusb_error_name(code);
    switch (code) {
        case LIBUSB_SUCCESS: return "success";
        case LIBUSB_ERROR_IO: return name + ": input/output error on the USB bus (cable, hub or power problem; try another port or a powered hub)";
        case LIBUSB_ERROR_INVALID_PARAM: return name + ": invalid parameter (a bug in the caller: endpoint, interface or buffer)";
        case LIBUSB_ERROR_ACCESS: return name + ": permission denied (install the udev rule for 0403:cb48, e.g. MODE=\"0664\" GROUP=\"plugdev\", and add the user to plugdev)";
        case LIBUSB_ERROR_NO_DEVICE: return name + ": the device is gone (unplugged or powered off)";
        case LIBUSB_ERROR_NOT_FOUND: return name + ": entity not found (interface or endpoint missing, or a kernel driver could not be detached)";
        case LIBUSB_ERROR_BUSY: return name + ": resource busy (another program, e.g. a second teleopd or libnifalcon, has claimed the interface)";
        case LIBUSB_ERROR_TIMEOUT: return name + ": operation timed out";
        case LIBUSB_ERROR_OVERFLOW: return name + ": overflow (the device sent more data than the buffer holds)";
        case LIBUSB_ERROR_PIPE: return name + ": pipe error (endpoint stalled or control request refused)";
        case LIBUSB_ERROR_INTERRUPTED: return name + ": system call interrupted (a signal arrived; retry)";
        case LIBUSB_ERROR_NO_MEM: return name + ": out of memory in libusb";
        case LIBUSB_ERROR_NOT_SUPPORTED: return name + ": operation not supported on this platform or by this driver";
        case LIBUSB_ERROR_OTHER: return name + ": unspecified libusb error";
        default: return "libusb error " + std::to_string(code) + " (" + name + ")";
    }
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
