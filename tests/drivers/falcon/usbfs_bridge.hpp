// Runs the real libusb backend against the Falcon emulator: umockdev (Debian's libumockdev,
// loaded with dlopen so the build needs no GLib flags) emulates /dev/bus/usb/001/001 and sysfs;
// an ioctl handler answers libusb's usbdevfs ioctls (SUBMITURB, REAPURB, DISCARDURB, claim...)
// by calling the emulator's EmulatedFunction, exactly as usb::EmulatedDevice would.
// The handler runs on umockdev's thread: every emulator access is under `mutex`.
#pragma once

#include <dlfcn.h>
#include <linux/ioctl.h>
#include <linux/usbdevice_fs.h>
#include <sys/ioctl.h>

#include <cerrno>
#include <cstddef>
#include <cstring>
#include <ctime>
#include <mutex>
#include <string>
#include <vector>

#include "drivers/falcon_emu/falcon_emulator.hpp"

namespace teleop::falcon::testing {

// umockdev's UMockdevIoctlData as laid out by its public header (GObject, then the fields).
struct IoctlData {
    void* g_class;
    unsigned ref_count;
    void* qdata;
    std::uint8_t* data;
    int data_len;
    unsigned long client_addr;
    void* priv;
};

struct UmockdevApi {
    void* lib = nullptr;
    void* gobject = nullptr;
    void* (*testbed_new)() = nullptr;
    int (*add_from_string)(void*, const char*, void**) = nullptr;
    int (*attach_ioctl)(void*, const char*, void*, void**) = nullptr;
    void* (*ioctl_base_new)() = nullptr;
    unsigned long (*get_request)(void*) = nullptr;
    IoctlData* (*get_arg)(void*) = nullptr;
    void (*complete)(void*, long, int) = nullptr;
    IoctlData* (*resolve)(IoctlData*, std::size_t, std::size_t, void**) = nullptr;
    int (*set_ptr)(IoctlData*, std::size_t, IoctlData*) = nullptr;
    void (*data_unref)(IoctlData*) = nullptr;
    unsigned long (*signal_connect)(void*, const char*, void*, void*, void*, int) = nullptr;
    void (*object_unref)(void*) = nullptr;

    std::string load() {
        lib = dlopen("libumockdev.so.0", RTLD_NOW | RTLD_GLOBAL);
        gobject = dlopen("libgobject-2.0.so.0", RTLD_NOW | RTLD_GLOBAL);
        if (lib == nullptr || gobject == nullptr) return std::string("dlopen umockdev/gobject failed: ") + dlerror();
        bool ok = true;
        auto sym = [&](void* h, const char* name, auto& fn) {
            void* p = dlsym(h, name);
            if (p == nullptr) ok = false;
            std::memcpy(&fn, &p, sizeof p);
        };
        sym(lib, "umockdev_testbed_new", testbed_new);
        sym(lib, "umockdev_testbed_add_from_string", add_from_string);
        sym(lib, "umockdev_testbed_attach_ioctl", attach_ioctl);
        sym(lib, "umockdev_ioctl_base_new", ioctl_base_new);
        sym(lib, "umockdev_ioctl_client_get_request", get_request);
        sym(lib, "umockdev_ioctl_client_get_arg", get_arg);
        sym(lib, "umockdev_ioctl_client_complete", complete);
        sym(lib, "umockdev_ioctl_data_resolve", resolve);
        sym(lib, "umockdev_ioctl_data_set_ptr", set_ptr);
        sym(lib, "umockdev_ioctl_data_unref", data_unref);
        sym(gobject, "g_signal_connect_data", signal_connect);
        sym(gobject, "g_object_unref", object_unref);
        return ok ? std::string() : "a umockdev/gobject symbol is missing";
    }
};

inline rt::Nanos real_now() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<rt::Nanos>(ts.tv_sec) * rt::kSecond + ts.tv_nsec;
}

class UsbfsBridge {
public:
    UsbfsBridge(UmockdevApi& api, falcon_emu::FalconEmulator& emu, std::mutex& mu, std::string serial)
        : api_(api), emu_(emu), mu_(mu), serial_(std::move(serial)) {}

    // Creates the testbed with one Falcon at bus 1 address 1; "" or what failed.
    std::string install() {
        testbed_ = api_.testbed_new();
        handler_ = api_.ioctl_base_new();
        if (testbed_ == nullptr || handler_ == nullptr) return "umockdev testbed or handler not created";
        void* cb = nullptr;
        auto fn = &UsbfsBridge::on_ioctl;
        std::memcpy(&cb, &fn, sizeof cb);
        api_.signal_connect(handler_, "handle-ioctl", cb, this, nullptr, 1 /* G_CONNECT_AFTER */);
        if (!api_.attach_ioctl(testbed_, "/dev/bus/usb/001/001", handler_, nullptr)) return "attach_ioctl failed";
        // Device 0403:cb48 (strings 1-3), one configuration, interface 0 vendor-specific with
        // bulk EP 0x81 IN and 0x02 OUT of 64 bytes: the FT232R as the Falcon presents it.
        const char* dev =
            "P: /devices/usb1/1-1\n"
            "N: bus/usb/001/001\n"
            "E: SUBSYSTEM=usb\nE: DEVTYPE=usb_device\nE: DRIVER=usb\n"
            "E: BUSNUM=001\nE: DEVNUM=001\nE: DEVNAME=/dev/bus/usb/001/001\n"
            "A: busnum=1\\n\nA: devnum=1\\n\nA: bConfigurationValue=1\\n\nA: speed=12\\n\n"
            "H: descriptors="
            "1201000200000008030448cb000601020301"  // device
            "09022000010100802d"                    // configuration
            "0904000002ffffff02"                    // interface 0
            "07058102400000"                        // EP 0x81 bulk IN 64
            "07050202400000\n";                     // EP 0x02 bulk OUT 64
        if (!api_.add_from_string(testbed_, dev, nullptr)) return "add_from_string failed";
        return {};
    }
    ~UsbfsBridge() {
        if (handler_) api_.object_unref(handler_);
        if (testbed_) api_.object_unref(testbed_);
    }

    unsigned long unknown_ioctls = 0;
    unsigned long last_unknown = 0;
    unsigned long urbs = 0;

private:
    struct Flying {
        IoctlData* urb;
        std::uint8_t ep;
        bool ready;
        rt::Nanos submitted;
        std::uint8_t in_data[64];
        std::size_t in_len;
        std::size_t in_offset;
    };

    static int on_ioctl(void* /*handler*/, void* client, void* self) {
        return static_cast<UsbfsBridge*>(self)->handle(client) ? 1 : 0;
    }

    usbdevfs_urb* urb_of(IoctlData* d) { return reinterpret_cast<usbdevfs_urb*>(d->data); }

    bool handle(void* client) {
        const unsigned long req = api_.get_request(client);
        IoctlData* arg = api_.get_arg(client);
        std::lock_guard<std::mutex> lock(mu_);
        switch (req) {
            case USBDEVFS_GET_CAPABILITIES: {
                IoctlData* d = api_.resolve(arg, 0, sizeof(std::uint32_t), nullptr);
                const std::uint32_t caps = USBDEVFS_CAP_BULK_CONTINUATION | USBDEVFS_CAP_NO_PACKET_SIZE_LIM |
                                           USBDEVFS_CAP_REAP_AFTER_DISCONNECT | USBDEVFS_CAP_ZERO_PACKET;
                std::memcpy(d->data, &caps, sizeof caps);
                api_.complete(client, 0, 0);
                api_.data_unref(d);
                return true;
            }
            case USBDEVFS_CLAIMINTERFACE:
            case USBDEVFS_RELEASEINTERFACE:
            case USBDEVFS_DISCONNECT_CLAIM:
            case USBDEVFS_CLEAR_HALT:
            case USBDEVFS_RESETEP:
                api_.complete(client, emu_.attached() ? 0 : -1, emu_.attached() ? 0 : ENODEV);
                return true;
            case USBDEVFS_GETDRIVER:
            case USBDEVFS_IOCTL:
                api_.complete(client, -1, ENODATA);  // no kernel driver bound
                return true;
            case USBDEVFS_SUBMITURB: return submit(client, arg);
            case USBDEVFS_REAPURB:
            case USBDEVFS_REAPURBNDELAY: return reap(client, arg);
            case USBDEVFS_DISCARDURB: {
                unsigned long addr = 0;
                std::memcpy(&addr, arg->data, sizeof addr);
                for (std::size_t i = 0; i < flying_.size(); ++i)
                    if (flying_[i].urb->client_addr == addr) {
                        discarded_.push_back(flying_[i]);
                        flying_.erase(flying_.begin() + static_cast<long>(i));
                        api_.complete(client, 0, 0);
                        return true;
                    }
                api_.complete(client, -1, EINVAL);
                return true;
            }
            default:
                ++unknown_ioctls;
                last_unknown = req;
                return false;
        }
    }

    bool submit(void* client, IoctlData* arg) {
        IoctlData* ud = api_.resolve(arg, 0, sizeof(usbdevfs_urb), nullptr);
        usbdevfs_urb* u = urb_of(ud);
        if (!emu_.attached()) {
            api_.complete(client, -1, ENODEV);
            api_.data_unref(ud);
            return true;
        }
        ++urbs;
        Flying f{ud, u->endpoint, true, real_now(), {}, 0, 0};
        u->status = 0;
        u->actual_length = 0;
        if (u->type == USBDEVFS_URB_TYPE_CONTROL) {
            std::uint8_t s[8];  // the setup packet, read in place (same address space)
            std::memcpy(s, u->buffer, sizeof s);
            const std::uint8_t type = s[0], request = s[1];
            const std::uint16_t value = static_cast<std::uint16_t>(s[2] | s[3] << 8);
            const std::uint16_t index = static_cast<std::uint16_t>(s[4] | s[5] << 8);
            const std::uint16_t length = static_cast<std::uint16_t>(s[6] | s[7] << 8);
            if (type & 0x80) {
                std::uint8_t desc[64];
                const std::size_t n = string_descriptor(request, value, desc);
                if (n == 0) u->status = -EPIPE;
                else {
                    // Delivered at reap time, straight into the client's buffer (same address
                    // space): data written while SUBMITURB is in progress does not survive it.
                    f.in_len = n < length ? n : length;
                    std::memcpy(f.in_data, desc, f.in_len);
                    f.in_offset = 8;
                    u->actual_length = static_cast<int>(f.in_len);
                }
            } else {
                u->status = emu_.on_control_out(type, request, value, index) == usb::Status::ok ? 0 : -EPIPE;
            }
        } else if (u->endpoint & 0x80) {
            f.ready = false;  // completes when the emulated FTDI has a packet for it
        } else {
            IoctlData* bd = api_.resolve(ud, offsetof(usbdevfs_urb, buffer), static_cast<std::size_t>(u->buffer_length), nullptr);
            const usb::Status s = emu_.on_bulk_out(u->endpoint, bd->data, static_cast<std::size_t>(u->buffer_length),
                                                   emu_.now() + rt::kSecond);
            api_.data_unref(bd);
            u->status = s == usb::Status::ok ? 0 : -EPIPE;
            u->actual_length = s == usb::Status::ok ? u->buffer_length : 0;
        }
        flying_.push_back(f);
        api_.complete(client, 0, 0);
        return true;
    }

    bool reap(void* client, IoctlData* arg) {
        std::vector<Flying>* from = &discarded_;
        std::size_t pick = 0;
        if (!discarded_.empty()) {
            urb_of(discarded_[0].urb)->status = -ENOENT;
        } else {
            from = &flying_;
            pick = flying_.size();
            for (std::size_t i = 0; i < flying_.size(); ++i) {
                if (!flying_[i].ready) poll_in(flying_[i]);
                if (flying_[i].ready) {
                    pick = i;
                    break;
                }
            }
            if (pick == flying_.size()) {
                api_.complete(client, -1, EAGAIN);
                return true;
            }
        }
        Flying f = (*from)[pick];
        from->erase(from->begin() + static_cast<long>(pick));
        if (f.in_len > 0) std::memcpy(static_cast<std::uint8_t*>(urb_of(f.urb)->buffer) + f.in_offset, f.in_data, f.in_len);
        IoctlData* p = api_.resolve(arg, 0, sizeof(void*), nullptr);
        api_.set_ptr(p, 0, f.urb);
        api_.complete(client, 0, 0);
        api_.data_unref(p);
        api_.data_unref(f.urb);
        return true;
    }

    void poll_in(Flying& f) {
        usbdevfs_urb* u = urb_of(f.urb);
        if (!emu_.attached()) {
            u->status = -ESHUTDOWN;  // what usbfs reports for URBs of a vanished device
            f.ready = true;
            return;
        }
        std::uint8_t pkt[64];
        std::size_t got = 0;
        const std::size_t cap = u->buffer_length < 64 ? static_cast<std::size_t>(u->buffer_length) : 64;
        usb::Status s = emu_.on_bulk_in(f.ep, pkt, cap, got, emu_.now());
        if (s == usb::Status::timeout) {
            // Nothing pending: the FT232R sends a status-only packet once its latency timer runs out.
            const rt::Nanos latency = emu_.ftdi().registers().latency_ms * rt::kMillisecond;
            if (real_now() - f.submitted < latency) return;
            s = emu_.on_bulk_in(f.ep, pkt, cap, got, emu_.now() + latency);
        }
        u->status = s == usb::Status::ok ? 0 : -EPIPE;
        u->actual_length = static_cast<int>(got);
        std::memcpy(f.in_data, pkt, got);  // copied into the client's buffer when reaped
        f.in_len = got;
        f.in_offset = 0;
        f.ready = true;
    }

    std::size_t string_descriptor(std::uint8_t request, std::uint16_t value, std::uint8_t* out) {
        if (request != 6 || (value >> 8) != 3) return 0;  // only GET_DESCRIPTOR(STRING)
        const unsigned i = value & 0xFF;
        if (i == 0) {
            const std::uint8_t langs[4] = {4, 3, 0x09, 0x04};
            std::memcpy(out, langs, 4);
            return 4;
        }
        const std::string s = i == 1 ? "FTDI" : i == 2 ? "FALCON HAPTIC" : i == 3 ? serial_ : "";
        if (s.empty() || 2 + 2 * s.size() > 64) return 0;
        out[0] = static_cast<std::uint8_t>(2 + 2 * s.size());
        out[1] = 3;
        for (std::size_t k = 0; k < s.size(); ++k) {
            out[2 + 2 * k] = static_cast<std::uint8_t>(s[k]);
            out[3 + 2 * k] = 0;
        }
        return out[0];
    }

    UmockdevApi& api_;
    falcon_emu::FalconEmulator& emu_;
    std::mutex& mu_;
    std::string serial_;
    void* testbed_ = nullptr;
    void* handler_ = nullptr;
    std::vector<Flying> flying_, discarded_;
};

}  // namespace teleop::falcon::testing
