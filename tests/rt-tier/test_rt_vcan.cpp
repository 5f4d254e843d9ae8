// SocketCanBus against the kernel's own CAN stack: AF_CAN, CAN_RAW, vcan0. Runs inside the rt tier's
// VM (make test-rt, tools/rt-tier/), where vcan0 exists; on a kernel without CAN or without vcan0
// every test is skipped and says so. Covered: open by name and a missing interface, the kernel
// receive filters (only the hand's replies reach the driver: the software filter sees nothing), the
// error-frame mask, a flood of foreign frames, a second process on the same interface, and the
// interface set down then up under the streaming Hand driver with the emulated hand on the bus.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <linux/can.h>
#include <mutex>
#include <linux/can/error.h>
#include <net/if.h>
#include <sched.h>
#include <string>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include "drivers/hand_emu/bridged.hpp"
#include "drivers/barrett/hand.hpp"
#include "drivers/can/emu_bus.hpp"
#include "drivers/can/fd_bridge.hpp"
#include "drivers/can/socketcan.hpp"
#include "drivers/hand_emu/hand_emu.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;
using namespace teleop::can;

namespace {

constexpr const char* kIf = "vcan0";

bool have_vcan() {
    const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) return false;
    ::close(fd);
    return ::if_nametoindex(kIf) != 0;
}

#define NEED_VCAN()                                                                               \
    do {                                                                                          \
        if (!have_vcan()) {                                                                       \
            print_message("no AF_CAN or no %s on this kernel: skipped (runs in make test-rt)\n", kIf); \
            skip();                                                                               \
        }                                                                                         \
    } while (0)

rt::Nanos mono() {
    timespec ts{};
    ::clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<rt::Nanos>(ts.tv_sec) * rt::kSecond + ts.tv_nsec;
}

// A raw CAN socket on vcan0 with no filter: the other node on the bus.
struct Peer {
    int fd = -1;
    Peer() {
        fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
        assert_true(fd >= 0);
        sockaddr_can a{};
        a.can_family = AF_CAN;
        a.can_ifindex = static_cast<int>(::if_nametoindex(kIf));
        assert_int_equal(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    }
    ~Peer() { ::close(fd); }
    void put(std::uint32_t id, std::initializer_list<int> bytes) const {
        can_frame cf{};
        cf.can_id = id;
        cf.can_dlc = static_cast<std::uint8_t>(bytes.size());
        int i = 0;
        for (int b : bytes) cf.data[i++] = static_cast<std::uint8_t>(b);
        // vcan never blocks long; a full socket buffer under a flood is retried
        while (::write(fd, &cf, sizeof cf) != static_cast<ssize_t>(sizeof cf)) {
            assert_true(errno == ENOBUFS || errno == EAGAIN);
            ::usleep(100);
        }
    }
};

std::unique_ptr<SocketCanBus> open_bus() {
    std::string err;
    auto bus = SocketCanBus::open(kIf, &err);
    if (!bus) print_message("open: %s\n", err.c_str());
    assert_non_null(bus.get());
    return bus;
}

void set_link(bool up) {
    const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
    assert_true(s >= 0);
    ifreq r{};
    std::strncpy(r.ifr_name, kIf, IFNAMSIZ - 1);
    assert_int_equal(::ioctl(s, SIOCGIFFLAGS, &r), 0);
    r.ifr_flags = static_cast<short>(up ? (r.ifr_flags | IFF_UP) : (r.ifr_flags & ~IFF_UP));
    assert_int_equal(::ioctl(s, SIOCSIFFLAGS, &r), 0);
    ::close(s);
}

}  // namespace

static void open_by_name_and_missing_interface(void**) {
    NEED_VCAN();
    auto bus = open_bus();
    assert_int_equal(bus->state(), BusState::kActive);
    std::string err;
    assert_null(SocketCanBus::open("vcan9", &err).get());
    print_message("missing: %s\n", err.c_str());
    assert_non_null(std::strstr(err.c_str(), "no network interface 'vcan9'"));
    assert_null(SocketCanBus::open("lo", &err).get());  // exists, but is not a CAN interface
    print_message("not CAN: %s\n", err.c_str());
    assert_non_null(std::strstr(err.c_str(), "'lo'"));
}

static void kernel_filters_pass_hand_replies_only(void**) {
    NEED_VCAN();
    auto bus = open_bus();
    Peer peer;
    peer.put(0x001, {0x05});                   // a host request: not ours
    peer.put(0x466, {0x85, 0, 2, 0});          // WAM puck 3's reply
    peer.put(0x563, {0x81, 0x86, 0xA0});       // F1 position: ours
    peer.put(0x12345678 | CAN_EFF_FLAG, {1});  // extended: not ours
    peer.put(0x5C6 | CAN_RTR_FLAG, {});        // a remote frame with a hand id: not ours
    peer.put(0x5C6, {0x99, 0, 0, 8});          // spread property reply: ours
    Frame f;
    assert_int_equal(bus->receive(f, rt::kSecond), RxStatus::kFrame);
    assert_int_equal(f.id, 0x563);
    assert_int_equal(f.data[0], 0x81);
    assert_int_equal(bus->receive(f, rt::kSecond), RxStatus::kFrame);
    assert_int_equal(f.id, 0x5C6);
    assert_int_equal(bus->receive(f, 20 * rt::kMillisecond), RxStatus::kTimeout);
    // the kernel dropped the rest: the software filter never saw them
    assert_int_equal(bus->counters().rx_filtered, 0);
    assert_int_equal(bus->counters().rx_frames, 2);
}

static void error_frame_mask(void**) {
    NEED_VCAN();
    auto bus = open_bus();
    Peer peer;
    Frame f;
    peer.put(CAN_ERR_FLAG | CAN_ERR_PROT, {0, 0, 0, 0, 0, 0, 0, 0});     // not in the mask
    peer.put(CAN_ERR_FLAG | CAN_ERR_LOSTARB, {1, 0, 0, 0, 0, 0, 0, 0});  // not in the mask
    assert_int_equal(bus->receive(f, 20 * rt::kMillisecond), RxStatus::kTimeout);
    assert_int_equal(bus->counters().rx_error_frames, 0);
    peer.put(CAN_ERR_FLAG | CAN_ERR_CRTL, {0, CAN_ERR_CRTL_RX_PASSIVE, 0, 0, 0, 0, 0, 0});
    assert_int_equal(bus->receive(f, 20 * rt::kMillisecond), RxStatus::kTimeout);
    assert_int_equal(bus->state(), BusState::kErrorPassive);
    peer.put(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0});
    assert_int_equal(bus->receive(f, 20 * rt::kMillisecond), RxStatus::kBusOff);
    assert_int_equal(bus->state(), BusState::kBusOff);
    Frame out;
    out.id = 0x00B;
    out.dlc = 1;
    assert_int_equal(bus->send(out), TxStatus::kBusOff);
    peer.put(CAN_ERR_FLAG | CAN_ERR_RESTARTED, {0, 0, 0, 0, 0, 0, 0, 0});
    bus->receive(f, 20 * rt::kMillisecond);
    assert_int_equal(bus->state(), BusState::kRestarted);
    assert_int_equal(bus->send(out), TxStatus::kOk);
    assert_int_equal(bus->counters().rx_error_frames, 3);
    assert_int_equal(bus->counters().bus_off_events, 1);
}

static void flood_of_foreign_frames(void**) {
    NEED_VCAN();
    auto bus = open_bus();
    Peer peer;
    constexpr int kFlood = 20000;  // far more than a socket's receive buffer holds
    for (int i = 0; i < kFlood; ++i) {
        if (i % 2) peer.put(static_cast<std::uint32_t>(i % 0x400), {i & 0xFF, 1, 2, 3, 4, 5, 6, 7});
        else peer.put((static_cast<std::uint32_t>(i) << 8) | CAN_EFF_FLAG, {i & 0xFF});
    }
    peer.put(0x583, {0x80, 0, 1});  // F3 position reply, after the flood
    Frame f;
    assert_int_equal(bus->receive(f, rt::kSecond), RxStatus::kFrame);
    assert_int_equal(f.id, 0x583);
    assert_int_equal(bus->counters().rx_frames, 1);
    assert_int_equal(bus->counters().rx_filtered, 0);
    assert_int_equal(bus->counters().rx_overflow, 0);
}

static void second_process_on_the_interface(void**) {
    NEED_VCAN();
    auto bus = open_bus();
    int ready[2];
    assert_int_equal(::pipe(ready), 0);
    const pid_t child = ::fork();
    assert_true(child >= 0);
    if (child == 0) {  // its own SocketCanBus on the same interface; exit 0 if it sees the reply
        std::string err;
        auto mine = SocketCanBus::open(kIf, &err);
        const char r = mine ? 'r' : 'e';
        (void)!::write(ready[1], &r, 1);
        Frame f;
        const bool ok = mine && mine->receive(f, 5 * rt::kSecond) == RxStatus::kFrame && f.id == 0x5A3;
        ::_exit(ok ? 0 : 1);
    }
    char r = 0;
    assert_int_equal(::read(ready[0], &r, 1), 1);
    assert_int_equal(r, 'r');
    Peer peer;
    peer.put(0x5A3, {0x81, 0, 0});  // one F1 reply: both processes receive it
    Frame f;
    assert_int_equal(bus->receive(f, rt::kSecond), RxStatus::kFrame);
    assert_int_equal(f.id, 0x5A3);
    int status = 0;
    assert_int_equal(::waitpid(child, &status, 0), child);
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);
    ::close(ready[0]);
    ::close(ready[1]);
}

// The Hand driver on SocketCanBus, the emulated hand on its own raw socket on vcan0 (bridged onto
// an emulated bus that follows CLOCK_MONOTONIC in a thread). vcan0 goes down mid-stream: the driver
// faults every digit (interface down), the hand holds; up again: frames flow, the fault latches and
// the held set-points are streamed, never a new target (docs/barretthand.md, bus-off / down).
static void interface_down_then_up_mid_stream(void**) {
    NEED_VCAN();
    auto sock = open_bus();
    Peer hand_port;
    can::EmuBus bus;
    const hand_emu::HandEmuConfig hc = hand_emu::bridged_hand_config();
    hand_emu::HandEmu hand(bus, hc);
    can::FdBridge bridge(bus, hand_port.fd);
    std::atomic<bool> stop{false};
    std::mutex hand_mu;  // the runner steps the emulated hand; the test reads its true angle
    std::thread runner([&] {
        const rt::Nanos t0 = mono();
        while (!stop.load(std::memory_order_acquire)) {
            {
                std::lock_guard<std::mutex> g(hand_mu);
                bridge.pump();
                bus.advance_to(mono() - t0);
            }
            std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
    });
    auto angle = [&] {
        std::lock_guard<std::mutex> g(hand_mu);
        return hand.truth(0).angle;
    };
    barrett::HandConfig dc = hand_emu::bridged_driver_config();
    dc.probe_timeout = 50 * rt::kMillisecond;  // real time in software emulation: generous
    dc.wake_wait = 100 * rt::kMillisecond;
    dc.get_timeout = 500 * rt::kMillisecond;
    dc.miss_limit = 1000000;  // replies late under emulation are not what this test is about
    barrett::Hand driver(*sock, dc);
    const std::string e = driver.start();
    print_message("start-up over vcan0: '%s'\n", e.c_str());
    assert_string_equal(e.c_str(), "");

    auto run_ms = [&](int n, double target) {
        for (int i = 0; i < n; ++i) {
            driver.set_target(0, target);
            driver.step(sock->now());
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
    };
    auto settle = [&](double want) {  // poll the hand's true angle with a generous bound
        for (int i = 0; i < 5000 && std::abs(angle() - want) > 0.01; ++i) run_ms(1, want);
    };
    settle(0.5);
    assert_int_equal(driver.state(), barrett::HandState::kStreaming);
    assert_true(std::abs(angle() - 0.5) < 0.01);

    const double measured_before = driver.digit(0).angle;
    set_link(false);
    for (int i = 0; i < 2000 && driver.state() != barrett::HandState::kFault; ++i) run_ms(1, 0.9);
    assert_int_equal(driver.state(), barrett::HandState::kFault);
    assert_int_equal(driver.digit(0).fault, barrett::DigitFault::kBusDown);
    print_message("down: %s\n", driver.fault_reason());
    run_ms(50, 0.9);
    const double held = driver.digit(0).target;  // frozen at the measured position
    print_message("down: hand at %.3f rad, driver measured %.3f before the fault, holds %.3f (target 0.9 after)\n",
                  angle(), measured_before, held);
    assert_true(std::abs(angle() - 0.5) < 0.02);  // the new target never reached the hand
    assert_true(std::abs(held - 0.9) > 0.3);

    const std::uint64_t tx_down = sock->counters().tx_frames;
    set_link(true);
    for (int i = 0; i < 5000 && sock->counters().tx_frames < tx_down + 200; ++i) run_ms(1, 0.9);
    assert_true(sock->counters().tx_frames >= tx_down + 200);       // frames flow again
    assert_int_equal(driver.state(), barrett::HandState::kFault);   // latched
    for (int i = 0; i < 3000 && std::abs(angle() - held) > 0.01; ++i) run_ms(1, 0.9);
    print_message("after up: hand at %.3f rad, driver set-point %.3f rad\n", angle(), driver.digit(0).target);
    assert_true(driver.digit(0).target == held);        // the held set-point, never the new 0.9
    assert_true(std::abs(angle() - held) < 0.02);
    stop.store(true, std::memory_order_release);
    runner.join();
}

// With RT_STREAM_S=S (the rt tier's can-log suite): the Hand driver on SocketCanBus streams for S
// seconds on an absolute 1 ms grid against teleop-hand-emu, a separate process on vcan0, while
// can-utils' candump records the bus; the log must show the 1 kHz schedule.
static void hand_streams_for_the_log(void**) {
    NEED_VCAN();
    const char* env = std::getenv("RT_STREAM_S");
    const double seconds = env ? std::atof(env) : 0.0;
    if (!(seconds > 0)) skip();
    // SCHED_FIFO 60 where granted, as the slave's hand loop runs on the rig (best effort here)
    const sched_param sp{60};
    if (::sched_setscheduler(0, SCHED_FIFO, &sp) != 0) print_message("SCHED_FIFO not granted: SCHED_OTHER\n");
    auto sock = open_bus();
    barrett::HandConfig dc;
    dc.probe_timeout = 50 * rt::kMillisecond;  // real time in software emulation: generous
    dc.get_timeout = 500 * rt::kMillisecond;
    dc.miss_limit = 1000000;  // a late reply under emulation is not what this run is about
    barrett::Hand driver(*sock, dc);
    const std::string e = driver.start();
    print_message("start-up against teleop-hand-emu: '%s'\n", e.c_str());
    assert_string_equal(e.c_str(), "");
    timespec next{};
    ::clock_gettime(CLOCK_MONOTONIC, &next);
    const rt::Nanos t0 = mono(), end = t0 + static_cast<rt::Nanos>(seconds * 1e9);
    std::uint64_t ticks = 0;
    rt::Nanos worst_age = 0;
    while (mono() < end) {
        const double s = 1e-9 * static_cast<double>(mono() - t0);
        for (int d = 0; d < 3; ++d) driver.set_target(d, 0.6 + 0.3 * std::sin(2 * barrett::kPi * 0.5 * s));
        driver.set_target(3, 1.0);
        driver.step(sock->now());
        ++ticks;
        if (ticks > 100) worst_age = std::max(worst_age, driver.digit(0).position_age);
        next.tv_nsec += 1'000'000;
        if (next.tv_nsec >= 1'000'000'000) next.tv_nsec -= 1'000'000'000, ++next.tv_sec;
        ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    }
    print_message("streamed %.1f s: %llu ticks (%.0f Hz), worst F1 position age %.1f ms (function only)\n", seconds,
                  static_cast<unsigned long long>(ticks), static_cast<double>(ticks) / seconds,
                  1e-6 * static_cast<double>(worst_age));
    assert_int_equal(driver.state(), barrett::HandState::kStreaming);
    assert_true(driver.counters().position_replies > 0 && driver.counters().strain_replies > 0);
}

int main() {
    if (std::getenv("RT_STREAM_S")) {
        const struct CMUnitTest stream[] = {cmocka_unit_test(hand_streams_for_the_log)};
        return cmocka_run_group_tests(stream, nullptr, nullptr);
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(open_by_name_and_missing_interface),
        cmocka_unit_test(kernel_filters_pass_hand_replies_only),
        cmocka_unit_test(error_frame_mask),
        cmocka_unit_test(flood_of_foreign_frames),
        cmocka_unit_test(second_process_on_the_interface),
        cmocka_unit_test(interface_down_then_up_mid_stream),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
