// The same Hand driver over the SocketCAN backend: its fd is one end of
// socketpair(AF_UNIX, SOCK_SEQPACKET) carrying struct can_frame, the other end is bridged onto the
// emulated bus with the emulated hand. Start-up runs against a bridge thread that keeps the
// emulated bus in step with CLOCK_MONOTONIC (short, generous timings); streaming then runs in
// lockstep on one thread, pumping the bridge between ticks.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <linux/can.h>
#include <linux/can/error.h>
#include <string>
#include <sys/socket.h>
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

namespace {

rt::Nanos mono() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<rt::Nanos>(ts.tv_sec) * rt::kSecond + ts.tv_nsec;
}


}  // namespace

static void hand_over_socketcan_backend(void**) {
    int sv[2];
    assert_int_equal(::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv), 0);
    std::string err;
    auto sock = can::SocketCanBus::from_fd(sv[0], &err);
    assert_non_null(sock.get());

    can::EmuBus bus;
    const hand_emu::HandEmuConfig hc = hand_emu::bridged_hand_config();
    hand_emu::HandEmu hand(bus, hc);
    can::FdBridge bridge(bus, sv[1]);

    barrett::HandConfig dc = hand_emu::bridged_driver_config();
    dc.miss_limit = 1000;
    barrett::Hand driver(*sock, dc);

    std::atomic<bool> stop{false};
    std::thread runner([&] {
        const rt::Nanos t0 = mono();
        while (!stop.load(std::memory_order_acquire)) {
            bridge.pump();
            bus.advance_to(mono() - t0);
            std::this_thread::sleep_for(std::chrono::microseconds(100));
        }
    });
    const std::string e = driver.start();
    stop.store(true, std::memory_order_release);
    runner.join();
    print_message("start-up over the socketpair: '%s'\n", e.c_str());
    assert_string_equal(e.c_str(), "");

    // lockstep: driver tick, then the bridge carries the frames and the bus runs 1 ms
    rt::Nanos t = bus.now();
    for (int i = 0; i < 600; ++i) {
        driver.set_target(0, 0.5);
        driver.set_target(3, 1.0);
        driver.step(t);
        bridge.pump();
        t += rt::kMillisecond;
        bus.advance_to(t);
        if (i > 10) {
            assert_true(driver.digit(0).position_age <= 2 * rt::kMillisecond);
            assert_true(driver.digit(1).strain_age <= 2 * rt::kMillisecond);
        }
    }
    assert_int_equal(driver.state(), barrett::HandState::kStreaming);
    assert_true(std::abs(hand.truth(0).angle - 0.5) < 0.01);
    assert_true(std::abs(hand.truth(3).angle - 1.0) < 0.01);
    assert_true(std::abs(driver.digit(0).angle - 0.5) < 0.01);
    assert_true(driver.digit(1).torque_valid);
    assert_true(std::abs(driver.digit(1).torque) < 0.1);
    assert_int_equal(driver.counters().missed[0], 0);
    assert_true(sock->counters().tx_frames > 1500);

    // the controller reports bus-off, then the restart, as error frames on the socket
    auto error_frame = [&](std::uint32_t cls) {
        can_frame cf{};
        cf.can_id = CAN_ERR_FLAG | cls;
        cf.can_dlc = 8;
        assert_int_equal(::send(sv[1], &cf, sizeof cf, 0), sizeof cf);
    };
    auto lockstep = [&](int n, double target) {
        for (int i = 0; i < n; ++i) {
            driver.set_target(0, target);
            driver.step(t);
            bridge.pump();
            t += rt::kMillisecond;
            bus.advance_to(t);
        }
    };
    error_frame(CAN_ERR_BUSOFF);
    lockstep(3, 0.9);
    assert_int_equal(sock->state(), can::BusState::kBusOff);
    assert_int_equal(driver.state(), barrett::HandState::kFault);
    assert_int_equal(driver.digit(0).fault, barrett::DigitFault::kBusOff);
    assert_true(std::strstr(driver.fault_reason(), "bus-off") != nullptr);
    const std::uint64_t tx_before = sock->counters().tx_frames;
    lockstep(20, 0.9);
    assert_int_equal(sock->counters().tx_frames, tx_before);  // silent while bus-off
    error_frame(CAN_ERR_RESTARTED);
    lockstep(200, 0.9);
    assert_int_equal(sock->state(), can::BusState::kActive);  // restarted, then frames flowed
    assert_true(sock->counters().tx_frames > tx_before + 300);
    assert_int_equal(driver.state(), barrett::HandState::kFault);  // latched, holding
    assert_true(std::abs(hand.truth(0).angle - 0.5) < 0.01);      // new targets ignored
    ::close(sv[1]);
}

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(hand_over_socketcan_backend)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
