#include "rt/teleopd/preflight.hpp"

#include <cstdio>
#include <fstream>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

#include "ipc/link/auth.hpp"
#include "rt/process.hpp"

#include <libusb-1.0/libusb.h>

namespace teleop::teleopd {
namespace {

int g_bad = 0;

void line(bool ok, const std::string& what, const std::string& fix) {
    std::printf("%-4s %-22s %s\n", ok ? "ok" : "FIX", what.c_str(), fix.c_str());
    if (!ok) ++g_bad;
}

// What enforce needs and best effort can do without: FIX under enforce, warn under best effort.
void soft(bool ok, bool strict, const std::string& what, const std::string& text) {
    if (ok || strict) return line(ok, what, text);
    std::printf("%-4s %-22s %s\n", "warn", what.c_str(), text.c_str());
}

std::string read_first_line(const char* path) {
    std::ifstream f(path);
    std::string s;
    if (f) std::getline(f, s);
    return s;
}

// Novint Falcons (FTDI 0403:cb48) libusb sees, without opening any; -1 if libusb cannot start.
int count_falcons() {
    libusb_context* ctx = nullptr;
    if (libusb_init(&ctx) != 0) return -1;
    libusb_device** list = nullptr;
    const ssize_t n = libusb_get_device_list(ctx, &list);
    int found = n < 0 ? -1 : 0;
    for (ssize_t i = 0; i < n; ++i) {
        libusb_device_descriptor d{};
        if (libusb_get_device_descriptor(list[i], &d) == 0 && d.idVendor == 0x0403 && d.idProduct == 0xcb48) ++found;
    }
    if (list != nullptr) libusb_free_device_list(list, 1);
    libusb_exit(ctx);
    return found;
}

std::string limit_text(std::uint64_t v) {
    return v == rt::kUnlimited ? "unlimited" : std::to_string(v);
}

}  // namespace

int preflight(const config::TeleopConfig& cfg) {
    g_bad = 0;
    const bool strict = cfg.rt.policy == config::RtPolicy::kEnforce;
    line(true, "config", cfg.source + " (role " + config::to_string(cfg.role) + ", rt.policy " +
                             config::to_string(cfg.rt.policy) + ")");
    const rt::RtEnvironment env = rt::probe_environment();
    soft(env.preempt_rt, strict, "PREEMPT_RT",
         env.preempt_rt ? "kernel " + env.kernel
                        : "not a PREEMPT_RT kernel (/sys/kernel/realtime: " + env.realtime_file +
                              "); install linux-image-rt-amd64 and boot it");
    int prio = 0;
    for (int p : {cfg.rt.io.priority, cfg.rt.link.priority, cfg.rt.estimator.priority}) prio = p > prio ? p : prio;
    const bool rtprio_ok = env.cap_sys_nice || env.rtprio_limit >= static_cast<std::uint64_t>(prio);
    line(rtprio_ok, "RLIMIT_RTPRIO",
         rtprio_ok ? limit_text(env.rtprio_limit) + (env.cap_sys_nice ? " (CAP_SYS_NICE)" : "")
                   : limit_text(env.rtprio_limit) + " < " + std::to_string(prio) +
                         "; set LimitRTPRIO=" + std::to_string(prio) + " in the unit, or rtprio in limits.conf");
    const std::uint64_t need = 256ull << 20;
    const bool memlock_ok = !cfg.rt.lock_memory || env.cap_ipc_lock || env.memlock_limit >= need;
    line(memlock_ok, "RLIMIT_MEMLOCK",
         memlock_ok ? limit_text(env.memlock_limit) + (env.cap_ipc_lock ? " (CAP_IPC_LOCK)" : "")
                    : limit_text(env.memlock_limit) + " bytes; set LimitMEMLOCK=infinity in the unit");
    const std::string isolated = read_first_line("/sys/devices/system/cpu/isolated");
    soft(!isolated.empty(), strict, "CPU isolation",
         isolated.empty() ? "no isolated CPUs; boot with isolcpus=/nohz_full= for the loops' CPUs"
                          : "isolated CPUs " + isolated);
    const long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    for (const auto& [name, l] : {std::pair{"rt.io.cpu", cfg.rt.io}, std::pair{"rt.link.cpu", cfg.rt.link},
                                  std::pair{"rt.estimator.cpu", cfg.rt.estimator}}) {
        if (l.cpu >= ncpu) line(false, name, "CPU " + std::to_string(l.cpu) + " does not exist (" +
                                                 std::to_string(ncpu) + " online)");
    }
    soft(env.cpu_dma_latency_writable, strict, "cpu_dma_latency",
         env.cpu_dma_latency_writable ? "/dev/cpu_dma_latency writable (held at 0 while running)"
                                      : "/dev/cpu_dma_latency: " + env.cpu_dma_latency_error +
                                            "; run as root or give the unit access to it");
    std::string err;
    link::Key key;
    const bool key_ok = link::load_key_file(cfg.link.key_file, &key, &err);
    line(key_ok, "link.key_file", key_ok ? cfg.link.key_file : err);
    if (cfg.role == config::Role::kSlave) {
        if (cfg.hand.emulated) {
            line(true, "hand", "emulated");
        } else {
            struct stat st{};
            const std::string path = "/sys/class/net/" + cfg.hand.can_interface;
            const bool up = stat(path.c_str(), &st) == 0;
            const std::string state = read_first_line((path + "/operstate").c_str());
            line(up && state != "down", "hand " + cfg.hand.can_interface,
                 !up ? "no such interface; load the CAN driver and run tools/deploy/teleop-can-setup"
                     : state == "down" ? "interface is down; ip link set " + cfg.hand.can_interface +
                                             " up type can bitrate 1000000 restart-ms 100"
                                       : "present, " + state);
        }
    } else if (cfg.falcon.emulated) {
        line(true, "falcon", "emulated");
    } else {
        const int found = count_falcons();
        line(found > cfg.falcon.usb_index, "falcon usb:" + std::to_string(cfg.falcon.usb_index),
             found < 0 ? "libusb cannot enumerate USB devices (is /dev/bus/usb readable?)"
             : found > cfg.falcon.usb_index
                 ? std::to_string(found) + " Novint Falcon(s) 0403:cb48 on the bus"
                 : std::to_string(found) + " Novint Falcon(s) 0403:cb48 on the bus; plug it in, check the cable and "
                                           "tools/deploy/99-novint-falcon.rules");
    }
    std::printf("%s\n", g_bad == 0 ? "pre-flight: ok" : "pre-flight: fix the lines marked FIX");
    return g_bad;
}

}  // namespace teleop::teleopd
