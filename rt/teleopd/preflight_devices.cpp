// The pre-flight's device and network lines: the Falcon (on the bus, its device node usable by the
// unit user), the CAN interface (up, 1 Mbit/s, restart-ms as teleop-can-setup sets them, from
// `ip -details link`), and link.bind (an address of this box).
#include <arpa/inet.h>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <string>
#include <sys/stat.h>

#include <libusb-1.0/libusb.h>

#include "rt/teleopd/preflight_report.hpp"

namespace teleop::teleopd {
namespace {

std::string first_line(const std::string& path) {
    std::ifstream f(path);
    std::string s;
    if (f) std::getline(f, s);
    return s;
}

// The Falcons (FTDI 0403:cb48) libusb sees, without opening any, as their usbfs nodes; -1 if
// libusb cannot start.
int falcon_nodes(std::string nodes[], int max) {
    libusb_context* ctx = nullptr;
    if (libusb_init(&ctx) != 0) return -1;
    libusb_device** list = nullptr;
    const ssize_t n = libusb_get_device_list(ctx, &list);
    int found = n < 0 ? -1 : 0;
    for (ssize_t i = 0; i < n; ++i) {
        libusb_device_descriptor d{};
        if (libusb_get_device_descriptor(list[i], &d) != 0 || d.idVendor != 0x0403 || d.idProduct != 0xcb48) continue;
        if (found < max) {
            char p[64];
            std::snprintf(p, sizeof p, "/dev/bus/usb/%03u/%03u", libusb_get_bus_number(list[i]), libusb_get_device_address(list[i]));
            nodes[found] = p;
        }
        ++found;
    }
    if (list != nullptr) libusb_free_device_list(list, 1);
    libusb_exit(ctx);
    return found;
}

void check_falcon(PreflightReport& r) {
    const int index = r.cfg().falcon.usb_index;
    std::string nodes[8];
    const int found = falcon_nodes(nodes, 8);
    const std::string what = "falcon usb:" + std::to_string(index);
    if (found < 0) return r.line(false, what, "libusb cannot enumerate USB devices (is /dev/bus/usb readable?)", "devices.falcon");
    if (found <= index)
        return r.line(false, what, std::to_string(found) + " Novint Falcon(s) 0403:cb48 on the bus; plug it in (USB and power), "
                                   "check the cable", "devices.falcon");
    const std::string& node = nodes[index < 8 ? index : 0];
    std::string e = unit_user_may(r, node, 6);  // read and write go together on a usbfs node
    r.line(e.empty(), what, e.empty() ? node + ", usable by the unit user"
                                      : node + ": " + e + "; /etc/udev/rules.d/99-novint-falcon.rules gives it to group "
                                                          "teleop: udevadm control --reload && udevadm trigger",
           "devices.falcon");
}

// `ip -details link show IF`'s output, "" if it fails.
std::string ip_details(const std::string& ifname) {
    std::FILE* p = ::popen(("ip -details link show dev '" + ifname + "' 2>/dev/null").c_str(), "r");
    if (p == nullptr) return "";
    std::string out;
    char buf[1024];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    ::pclose(p);
    return out;
}

std::string word_after(const std::string& text, const std::string& key) {
    const std::size_t at = text.find(key + " ");
    if (at == std::string::npos) return "";
    const std::size_t b = at + key.size() + 1;
    return text.substr(b, text.find_first_of(" \n", b) - b);
}

void check_can(PreflightReport& r) {
    const std::string& ifn = r.cfg().hand.can_interface;
    const std::string what = "hand " + ifn;
    const std::string setup = "systemctl start teleop-can@" + ifn + " (teleop-can-setup " + ifn + ")";
    // Run by teleopd-slave@IFNAME (its Environment=): the unit set up and waits for IFNAME only.
    if (const char* unit_if = std::getenv("TELEOP_UNIT_CAN_INTERFACE"); unit_if != nullptr && *unit_if != '\0' && ifn != unit_if)
        return r.line(false, what,
                      std::string("the unit is teleopd-slave@") + unit_if + ", which sets up and waits for " + unit_if +
                          ": enable teleopd-slave@" + ifn + " instead, or name " + unit_if + " here",
                      "devices.hand");
    struct stat st {};
    if (::stat(("/sys/class/net/" + ifn).c_str(), &st) != 0)
        return r.line(false, what, "no such interface; plug the adapter in, load its driver, then " + setup, "devices.hand");
    const std::string state = first_line("/sys/class/net/" + ifn + "/operstate");
    const std::string d = ip_details(ifn);
    if (d.find("state DOWN") != std::string::npos || state == "down")
        return r.line(false, what, "interface is down; " + setup, "devices.hand");
    if (d.find(" vcan ") != std::string::npos || d.find("link/can") == std::string::npos || ifn.rfind("vcan", 0) == 0)
        return r.line(true, what, "up (virtual: no bit timing)", "devices.hand");
    const std::string bitrate = word_after(d, "bitrate"), restart = word_after(d, "restart-ms");
    const bool ok = bitrate == "1000000" && restart == "100";
    r.line(ok, what,
           "up, bitrate " + (bitrate.empty() ? "?" : bitrate) + ", restart-ms " + (restart.empty() ? "?" : restart) +
               (ok ? "" : "; the hand needs 1000000 and 100: " + setup),
           "devices.hand");
}

void check_bind(PreflightReport& r) {
    const std::string& bind = r.cfg().link.bind;
    in_addr want{};
    if (bind == "0.0.0.0" || ::inet_pton(AF_INET, bind.c_str(), &want) != 1)
        return r.line(true, "link.bind", bind + " (any address)", "link.bind");
    ifaddrs* list = nullptr;
    std::string owner;
    if (::getifaddrs(&list) == 0) {
        for (ifaddrs* a = list; a != nullptr; a = a->ifa_next)
            if (a->ifa_addr && a->ifa_addr->sa_family == AF_INET &&
                reinterpret_cast<sockaddr_in*>(a->ifa_addr)->sin_addr.s_addr == want.s_addr)
                owner = a->ifa_name;
        ::freeifaddrs(list);
    }
    r.line(!owner.empty(), "link.bind",
           owner.empty() ? bind + " is not an address of this box (ip -4 addr; docs/deploy.md step 3)" : bind + " on " + owner,
           "link.bind");
}

}  // namespace

void check_devices(PreflightReport& r) {
    const config::TeleopConfig& cfg = r.cfg();
    if (cfg.role == config::Role::kSlave) {
        if (cfg.hand.emulated) r.line(true, "hand", "emulated", "devices.hand");
        else check_can(r);
    } else if (cfg.falcon.emulated) {
        r.line(true, "falcon", "emulated", "devices.falcon");
    } else {
        check_falcon(r);
    }
    check_bind(r);
}

}  // namespace teleop::teleopd
