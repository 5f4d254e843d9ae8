// The SocketCAN backend through the socketpair(AF_UNIX, SOCK_SEQPACKET) seam: framing of struct
// can_frame, the hand-reply filter, error frames -> states, short records, timeouts, a full
// transmit queue, the peer going away. (The kernel tier with vcan comes later.)
#include <cstring>
#include <linux/can.h>
#include <linux/can/error.h>
#include <memory>
#include <string>
#include <sys/socket.h>
#include <unistd.h>

#include "drivers/can/socketcan.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;
using namespace teleop::can;

namespace {
struct Pair {
    int peer = -1;
    std::unique_ptr<SocketCanBus> bus;
    Pair() {
        int sv[2];
        assert_int_equal(::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv), 0);
        std::string err;
        bus = SocketCanBus::from_fd(sv[0], &err);
        assert_non_null(bus.get());
        peer = sv[1];
    }
    ~Pair() {
        if (peer >= 0) ::close(peer);
    }
    void put(std::uint32_t id, std::initializer_list<int> bytes) {
        can_frame cf{};
        cf.can_id = id;
        cf.can_dlc = static_cast<std::uint8_t>(bytes.size());
        int i = 0;
        for (int b : bytes) cf.data[i++] = static_cast<std::uint8_t>(b);
        assert_int_equal(::write(peer, &cf, sizeof cf), sizeof cf);
    }
};
}  // namespace

static void send_writes_can_frame(void**) {
    Pair p;
    Frame f;
    f.id = 0x00B;
    f.dlc = 6;
    const std::uint8_t d[] = {0xB0, 0x00, 0xA0, 0x86, 0x01, 0x00};
    std::memcpy(f.data, d, 6);
    assert_int_equal(p.bus->send(f), TxStatus::kOk);
    can_frame cf{};
    assert_int_equal(::read(p.peer, &cf, sizeof cf), sizeof cf);
    assert_int_equal(cf.can_id, 0x00B);
    assert_int_equal(cf.can_dlc, 6);
    assert_memory_equal(cf.data, d, 6);
    f.dlc = 9;
    assert_int_equal(p.bus->send(f), TxStatus::kError);
    assert_int_equal(p.bus->counters().tx_frames, 1);
}

static void receive_filters_hand_replies(void**) {
    Pair p;
    p.put(0x001, {0x05});                    // a host request: not ours
    p.put(0x466, {0x85, 0, 2, 0});           // WAM puck 3's reply
    p.put(0x563, {0x81, 0x86, 0xA0});        // F1 position: ours
    p.put(0x5C6, {0x99, 0, 0, 8});           // spread property reply: ours
    p.put(0x12345678 | CAN_EFF_FLAG, {1});   // extended: not ours
    Frame f;
    assert_int_equal(p.bus->receive(f, 0), RxStatus::kFrame);
    assert_int_equal(f.id, 0x563);
    assert_int_equal(f.dlc, 3);
    assert_int_equal(f.data[0], 0x81);
    assert_int_equal(p.bus->receive(f, 0), RxStatus::kFrame);
    assert_int_equal(f.id, 0x5C6);
    assert_int_equal(p.bus->receive(f, 0), RxStatus::kTimeout);
    assert_int_equal(p.bus->counters().rx_filtered, 3);
    p.bus->set_hand_filter(false);
    p.put(0x001, {0x05});
    assert_int_equal(p.bus->receive(f, 0), RxStatus::kFrame);
    assert_int_equal(f.id, 0x001);
}

static void error_frames_to_states(void**) {
    Pair p;
    Frame f;
    p.put(CAN_ERR_FLAG | CAN_ERR_CRTL, {0, CAN_ERR_CRTL_RX_WARNING, 0, 0, 0, 0, 0, 0});
    assert_int_equal(p.bus->receive(f, 0), RxStatus::kTimeout);
    assert_int_equal(p.bus->state(), BusState::kErrorWarning);
    p.put(CAN_ERR_FLAG | CAN_ERR_CRTL, {0, CAN_ERR_CRTL_TX_PASSIVE, 0, 0, 0, 0, 0, 0});
    p.bus->receive(f, 0);
    assert_int_equal(p.bus->state(), BusState::kErrorPassive);
    p.put(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0});
    assert_int_equal(p.bus->receive(f, 0), RxStatus::kBusOff);
    assert_int_equal(p.bus->state(), BusState::kBusOff);
    assert_int_equal(p.bus->counters().bus_off_events, 1);
    Frame out;
    out.id = 0x00B;
    out.dlc = 1;
    assert_int_equal(p.bus->send(out), TxStatus::kBusOff);
    p.put(CAN_ERR_FLAG | CAN_ERR_RESTARTED, {0, 0, 0, 0, 0, 0, 0, 0});
    p.bus->receive(f, 0);
    assert_int_equal(p.bus->state(), BusState::kRestarted);
    assert_int_equal(p.bus->send(out), TxStatus::kOk);
    assert_int_equal(p.bus->state(), BusState::kActive);
    assert_int_equal(p.bus->counters().rx_error_frames, 4);
    assert_int_equal(p.bus->counters().restarts, 1);
    // the states read differently
    assert_true(std::strcmp(describe(BusState::kBusOff), describe(BusState::kRestarted)) != 0);
    assert_true(std::strstr(describe(BusState::kBusOff), "bus-off") != nullptr);
    assert_true(std::strstr(describe(BusState::kDown), "down") != nullptr);
}

static void malformed_records(void**) {
    Pair p;
    const std::uint8_t junk[5] = {1, 2, 3, 4, 5};
    assert_int_equal(::write(p.peer, junk, sizeof junk), 5);
    can_frame cf{};
    cf.can_id = 0x563;
    cf.can_dlc = 12;  // not a classic CAN length
    assert_int_equal(::write(p.peer, &cf, sizeof cf), sizeof cf);
    p.put(0x566, {0x99, 0, 0, 8});
    Frame f;
    assert_int_equal(p.bus->receive(f, 0), RxStatus::kFrame);
    assert_int_equal(f.id, 0x566);
    assert_int_equal(p.bus->counters().rx_malformed, 2);
}

static void timeout_and_wakeup(void**) {
    Pair p;
    Frame f;
    const rt::Nanos t0 = p.bus->now();
    assert_int_equal(p.bus->receive(f, 3 * rt::kMillisecond), RxStatus::kTimeout);
    assert_true(p.bus->now() - t0 >= 3 * rt::kMillisecond);
    p.put(0x583, {0x80, 0, 1});
    assert_int_equal(p.bus->receive(f, rt::kSecond), RxStatus::kFrame);
}

static void full_queue_and_peer_gone(void**) {
    Pair p;
    Frame f;
    f.id = 0x405;
    f.dlc = 1;
    TxStatus s = TxStatus::kOk;
    int sent = 0;
    for (int i = 0; i < 100000 && s == TxStatus::kOk; ++i) {
        s = p.bus->send(f);
        if (s == TxStatus::kOk) ++sent;
    }
    assert_int_equal(s, TxStatus::kQueueFull);
    assert_true(sent > 0);
    assert_int_equal(p.bus->counters().tx_queue_full, 1);
    ::close(p.peer);
    p.peer = -1;
    Frame in;
    assert_int_equal(p.bus->receive(in, 0), RxStatus::kDown);
    assert_int_equal(p.bus->state(), BusState::kDown);
    assert_int_equal(p.bus->send(f), TxStatus::kDown);
}

static void open_reports_missing_interface(void**) {
    std::string err;
    auto b = SocketCanBus::open("nosuchcan9", &err);
    assert_null(b.get());
    print_message("%s\n", err.c_str());
    // this machine's kernel may have no CAN at all; either way the message names the fix
    assert_true(err.find("nosuchcan9") != std::string::npos || err.find("SocketCAN") != std::string::npos);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(send_writes_can_frame),   cmocka_unit_test(receive_filters_hand_replies),
        cmocka_unit_test(error_frames_to_states),  cmocka_unit_test(malformed_records),
        cmocka_unit_test(timeout_and_wakeup),      cmocka_unit_test(full_queue_and_peer_gone),
        cmocka_unit_test(open_reports_missing_interface),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
