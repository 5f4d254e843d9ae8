// teleop-hand-emu --can IFNAME: the emulated BarrettHand (its four pucks, finger physics and the
// object in the hand, drivers/hand_emu) on a real SocketCAN interface. A raw CAN socket is bridged
// onto the emulated bus as one node (FdBridge, the same piece the socketpair suites use), and the
// bus is kept in step with CLOCK_MONOTONIC, so a SocketCanBus on the same interface -- teleopd's
// hand loop inside the rt tier's VM on vcan0, or on the bench over a USB-CAN adapter and a loop-back
// cable -- talks to it exactly as to the real hand.
#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sched.h>
#include <string>
#include <sys/socket.h>
#include <unistd.h>

#include "drivers/can/emu_bus.hpp"
#include "drivers/can/fd_bridge.hpp"
#include "drivers/hand_emu/hand_emu.hpp"
#include "drivers/hand_emu/objects.hpp"
#include "tools/teleop-hand-emu/check_log.hpp"

using namespace teleop;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

void usage(FILE* out) {
    std::fprintf(out,
                 "usage: teleop-hand-emu --can IFNAME [--objects FILE] [--object NAME] [--seed N] [--duration S]\n"
                 "       teleop-hand-emu --check-log FILE [--min-seconds S]\n"
                 "  the emulated BarrettHand BH8-280 (pucks 11..14, physics, object) on a SocketCAN\n"
                 "  interface, e.g. vcan0, or can0 with a loop-back cable to the host's adapter\n"
                 "  --objects FILE the objects file (default /etc/teleop/objects.toml, as make install puts it)\n"
                 "  --object NAME  an object of that file, e.g. tennis-ball (default: none)\n"
                 "  --seed N       seed of the strain-gauge noise (default 1)\n"
                 "  --duration S   stop after S seconds (default: until SIGINT/SIGTERM)\n"
                 "  --priority P   run at SCHED_FIFO priority P (1-99; default: SCHED_OTHER), so the\n"
                 "                 pucks answer in time on a loaded machine\n"
                 "  --idle-wait-ms M  with no frame on the emulated bus, wait up to M ms (1-20, default 1)\n"
                 "                 for the next one; the pucks' 1 kHz physics then catches up in one\n"
                 "                 step. Saves wake-ups where they are dear (software emulation)\n"
                 "  --check-log FILE  measure the hand's 1 kHz schedule in a candump -l log (the project's\n"
                 "                 parser); fails on an unparsable line or less than --min-seconds\n"
                 "                 (default 10) of streaming\n"
                 "  --version      print the version and exit\n");
}

rt::Nanos mono() {
    timespec ts{};
    ::clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<rt::Nanos>(ts.tv_sec) * rt::kSecond + ts.tv_nsec;
}


// A raw CAN socket that receives what a hand puck would: every data frame except the pucks'
// own group replies (those come from us, and CAN_RAW does not loop our own frames back anyway).
int open_can(const std::string& ifname, std::string* err) {
    if (ifname.empty() || ifname.size() >= IFNAMSIZ) return *err = "CAN interface name '" + ifname + "' is empty or too long", -1;
    const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) return *err = std::string("socket(PF_CAN, SOCK_RAW, CAN_RAW): ") + std::strerror(errno) +
                              " (load the can and can_raw modules)", -1;
    const unsigned idx = ::if_nametoindex(ifname.c_str());
    if (idx == 0) {
        ::close(fd);
        return *err = "no network interface '" + ifname + "'; list them with `ip link`", -1;
    }
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(idx);
    if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
        *err = "bind to CAN interface '" + ifname + "': " + std::strerror(errno);
        ::close(fd);
        return -1;
    }
    return fd;
}

}  // namespace

int main(int argc, char** argv) {
    std::string ifname;
    hand_emu::HandEmuConfig hc;
    double duration_s = 0, min_stream_s = 10;
    int priority = 0;
    long idle_wait_ms = 1;
    std::string check_path;
    std::string objects_path = "/etc/teleop/objects.toml", object_name;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const bool has_value = i + 1 < argc;
        if (a == "--help" || a == "-h") return usage(stdout), 0;
        if (a == "--version") {
            std::printf("teleop-hand-emu (teleop firmware): emulated BarrettHand BH8-280, puck firmware %d\n", hc.version);
            return 0;
        }
        if (a == "--can" && has_value) {
            ifname = argv[++i];
        } else if (a == "--check-log" && has_value) {
            check_path = argv[++i];
        } else if (a == "--min-seconds" && has_value) {
            char* end = nullptr;
            min_stream_s = std::strtod(argv[++i], &end);
            if (*end != '\0' || !(min_stream_s >= 0)) return std::fprintf(stderr, "teleop-hand-emu: --min-seconds wants seconds >= 0, got '%s'\n", argv[i]), 2;
        } else if (a == "--priority" && has_value) {
            char* end = nullptr;
            priority = static_cast<int>(std::strtol(argv[++i], &end, 10));
            if (*end != '\0' || priority < 1 || priority > 99) return std::fprintf(stderr, "teleop-hand-emu: --priority wants 1-99, got '%s'\n", argv[i]), 2;
        } else if (a == "--idle-wait-ms" && has_value) {
            char* end = nullptr;
            idle_wait_ms = std::strtol(argv[++i], &end, 10);
            if (*end != '\0' || idle_wait_ms < 1 || idle_wait_ms > 20) return std::fprintf(stderr, "teleop-hand-emu: --idle-wait-ms wants 1-20, got '%s'\n", argv[i]), 2;
        } else if (a == "--objects" && has_value) {
            objects_path = argv[++i];
        } else if (a == "--object" && has_value) {
            object_name = argv[++i];
        } else if (a == "--seed" && has_value) {
            char* end = nullptr;
            hc.seed = std::strtoull(argv[++i], &end, 10);
            if (*end != '\0' || hc.seed == 0) return std::fprintf(stderr, "teleop-hand-emu: --seed wants an integer >= 1, got '%s'\n", argv[i]), 2;
        } else if (a == "--duration" && has_value) {
            char* end = nullptr;
            duration_s = std::strtod(argv[++i], &end);
            if (*end != '\0' || !(duration_s > 0)) return std::fprintf(stderr, "teleop-hand-emu: --duration wants seconds > 0, got '%s'\n", argv[i]), 2;
        } else {
            std::fprintf(stderr, "teleop-hand-emu: unknown or incomplete argument '%s'\n", a.c_str());
            usage(stderr);
            return 2;
        }
    }
    if (!check_path.empty()) return hand_emu_tool::check_log(check_path, min_stream_s);
    hand_emu::ObjectTable objects;
    if (!object_name.empty()) {
        std::string load_error;
        if (!hand_emu::load_objects(objects_path, &objects, &load_error)) {
            std::fprintf(stderr, "teleop-hand-emu: %s\n", load_error.c_str());
            return 2;
        }
        hc.object = objects.find(object_name);
        if (hc.object == nullptr) {
            std::fprintf(stderr, "teleop-hand-emu: %s has no object '%s'; it has: %s\n", objects_path.c_str(),
                         object_name.c_str(), objects.names().c_str());
            return 2;
        }
    }
    if (ifname.empty()) {
        std::fprintf(stderr, "teleop-hand-emu: --can IFNAME or --check-log FILE is required\n");
        usage(stderr);
        return 2;
    }
    std::string err;
    const int fd = open_can(ifname, &err);
    if (fd < 0) {
        std::fprintf(stderr, "teleop-hand-emu: %s\n", err.c_str());
        return 1;
    }
    if (priority > 0) {
        const sched_param sp{priority};
        if (::sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
            std::fprintf(stderr, "teleop-hand-emu: SCHED_FIFO priority %d: %s (needs CAP_SYS_NICE or an rtprio limit)\n",
                         priority, std::strerror(errno));
            ::close(fd);
            return 1;
        }
    }
    struct sigaction sa{};
    sa.sa_handler = on_signal;
    ::sigaction(SIGINT, &sa, nullptr);
    ::sigaction(SIGTERM, &sa, nullptr);

    can::EmuBus bus;
    hand_emu::HandEmu hand(bus, hc);
    can::FdBridge bridge(bus, fd);
    std::printf("teleop-hand-emu: BarrettHand pucks 11..14 on %s, object %s\n", ifname.c_str(),
                hc.object != nullptr ? hc.object->name.c_str() : "none");
    std::fflush(stdout);

    // The bus's virtual time follows CLOCK_MONOTONIC: wait for a host frame or the bus's next
    // event (at most 1 ms), run the bus up to now, carry the frames onto it (stamped with their
    // arrival), run it again. Never less than kMinNap: behind time, one advance_to catches up
    // anyway, and at SCHED_FIFO a loop that never sleeps would starve everything else on its CPU.
    // While no frame is queued or on the wire, the only events are the pucks' physics timers, which
    // nothing outside sees until a request comes: with --idle-wait-ms they run in one batch then.
    const rt::Nanos t0 = mono();
    const rt::Nanos end = duration_s > 0 ? t0 + static_cast<rt::Nanos>(duration_s * 1e9) : 0;
    const rt::Nanos idle_wait = idle_wait_ms * rt::kMillisecond;
    while (!g_stop && (end == 0 || mono() < end)) {
        // quiet: no frame on the wire (its wire time would grow) and none queued at any node
        bool quiet = bus.busy_until(bus.now() + 1) == bus.busy_until(bus.now());
        for (int port = 0; port < can::EmuBus::kMaxPorts && quiet; ++port) quiet = bus.pending_tx(port) == 0;
        const rt::Nanos wait = bus.next_event_time() - (mono() - t0);
        constexpr rt::Nanos kMinNap = 50 * rt::kMicrosecond;
        const rt::Nanos nap = quiet && idle_wait > rt::kMillisecond ? idle_wait
                                                                    : std::clamp<rt::Nanos>(wait, kMinNap, rt::kMillisecond);
        pollfd p{fd, POLLIN, 0};
        const timespec ts{0, static_cast<long>(nap)};
        ::ppoll(&p, 1, &ts, nullptr);
        bus.advance_to(mono() - t0);
        bridge.pump();
        bus.advance_to(mono() - t0);
    }
    std::printf("teleop-hand-emu: stopped after %.1f s, %llu frames on the bus\n",
                static_cast<double>(mono() - t0) / 1e9, static_cast<unsigned long long>(bus.stats().frames));
    ::close(fd);
    return 0;
}
