// The emulated bus: bit accounting, arbitration, timing, fault injection, bus-off.
#include "tests/support/cmocka.hpp"

#include <initializer_list>

#include "drivers/can/emu_bus.hpp"
#include "drivers/can/emu_port.hpp"
#include "drivers/can/wire_log.hpp"

using namespace teleop;
using namespace teleop::can;

static Frame mk(std::uint32_t id, int dlc, std::uint8_t fill = 0) {
    Frame f;
    f.id = id;
    f.dlc = static_cast<std::uint8_t>(dlc);
    for (int i = 0; i < dlc; ++i) f.data[i] = fill;
    return f;
}

static void bit_accounting(void**) {
    // 47 + 8n unstuffed; worst case adds floor((33 + 8n) / 4)
    assert_int_equal(frame_bits_unstuffed(mk(0x405, 1)), 55);
    assert_int_equal(frame_bits_worst_case(mk(0x405, 0)), 55);
    assert_int_equal(frame_bits_worst_case(mk(0x405, 1)), 65);
    assert_int_equal(frame_bits_worst_case(mk(0x563, 3)), 85);
    assert_int_equal(frame_bits_worst_case(mk(0x566, 4)), 95);
    assert_int_equal(frame_bits_worst_case(mk(0x00B, 6)), 115);
    assert_int_equal(frame_bits_worst_case(mk(0x405, 8)), 135);
    Frame ext = mk(0x1234567 | kEffFlag, 8);
    assert_int_equal(frame_bits_unstuffed(ext), 131);
    assert_int_equal(frame_bits_worst_case(ext), 131 + (54 + 64 - 1) / 4);
    // id 0, DLC 0: SOF..CRC is 34 dominant bits, one stuff bit after every fifth -> 6
    assert_int_equal(frame_crc15(mk(0, 0)), 0);
    assert_int_equal(frame_bits_exact(mk(0, 0)), 53);
    // exact is bounded by the two
    for (int dlc = 0; dlc <= 8; ++dlc)
        for (std::uint32_t id : {0x000U, 0x00BU, 0x405U, 0x563U, 0x7FFU})
            for (int fill : {0x00, 0xFF, 0x55, 0x0F, 0x3C}) {
                const Frame f = mk(id, dlc, static_cast<std::uint8_t>(fill));
                assert_true(frame_bits_exact(f) >= frame_bits_unstuffed(f));
                assert_true(frame_bits_exact(f) <= frame_bits_worst_case(f));
            }
}

static void arbitration_and_timing(void**) {
    EmuBus bus;
    EmuPort a(bus), b(bus), c(bus);
    assert_int_equal(a.send(mk(0x563, 3)), TxStatus::kOk);
    assert_int_equal(b.send(mk(0x00B, 6)), TxStatus::kOk);
    Frame f;
    // both ready at 0: 0x00B wins and takes 115 us worst-case; 0x563 follows, done at 200 us
    bus.advance_to(114'999);
    assert_int_equal(c.receive(f, 0), RxStatus::kTimeout);
    bus.advance_to(115'000);
    assert_int_equal(c.receive(f, 0), RxStatus::kFrame);
    assert_int_equal(f.id, 0x00B);
    assert_int_equal(bus.busy_until(150'000), 150'000);
    bus.advance_to(199'999);
    assert_int_equal(c.receive(f, 0), RxStatus::kTimeout);
    bus.advance_to(200'000);
    assert_int_equal(c.receive(f, 0), RxStatus::kFrame);
    assert_int_equal(f.id, 0x563);
    // the sender does not hear itself; the other port heard both
    assert_int_equal(a.receive(f, 0), RxStatus::kFrame);
    assert_int_equal(f.id, 0x00B);
    assert_int_equal(a.receive(f, 0), RxStatus::kTimeout);
    assert_int_equal(bus.stats().frames, 2);
    assert_int_equal(bus.stats().bits, 200);
    assert_int_equal(bus.busy_until(1'000'000), 200'000);
    // a port's own queue is FIFO: its second frame waits even with a lower id
    a.send(mk(0x300, 0));
    a.send(mk(0x001, 0));
    b.send(mk(0x200, 0));
    bus.advance_to(bus.now() + 1'000'000);
    assert_int_equal(c.receive(f, 0), RxStatus::kFrame);
    assert_int_equal(f.id, 0x200);
    assert_int_equal(c.receive(f, 0), RxStatus::kFrame);
    assert_int_equal(f.id, 0x300);
    assert_int_equal(c.receive(f, 0), RxStatus::kFrame);
    assert_int_equal(f.id, 0x001);
}

// The wire tap sees each frame's send, start and end; the log's window slides (not ms-aligned).
static void wire_log_times_and_sliding_window(void**) {
    EmuBus bus;
    EmuPort a(bus), b(bus);
    WireLog log(8);
    bus.set_tap(&log);
    a.send(mk(0x563, 3));
    b.send(mk(0x00B, 6));
    bus.advance_to(2'600'000);
    a.send(mk(0x00C, 6));  // 2600-2715 us
    bus.advance_to(3'200'000);
    b.send(mk(0x00D, 6));  // 3200-3315 us
    bus.advance_to(5'000'000);
    assert_int_equal(log.size(), 4);
    assert_int_equal(log[0].f.id, 0x00B);
    assert_int_equal(log[0].port, b.port());
    assert_int_equal(log[0].ready_at, 0);
    assert_int_equal(log[0].start, 0);
    assert_int_equal(log[0].end, 115'000);
    // 0x563 was queued at 0 too and lost arbitration: it waited the 115 us of 0x00B
    assert_int_equal(log[1].f.id, 0x563);
    assert_int_equal(log[1].ready_at, 0);
    assert_int_equal(log[1].start, 115'000);
    assert_int_equal(log[1].end, 200'000);
    assert_int_equal(log[3].ready_at, 3'200'000);
    assert_int_equal(log.busy_in(2'650'000, 3'250'000), 65'000 + 50'000);
    // every ms-aligned window holds at most 200 us; [2600, 3600) holds 230
    assert_int_equal(log.worst_window(1'000'000), 230'000);
    // a full log keeps what it had and counts the rest
    for (int i = 0; i < 6; ++i) a.send(mk(0x100, 0));
    bus.advance_to(6'000'000);
    assert_int_equal(log.size(), 8);
    assert_int_equal(log.lost(), 2);
}

static void receive_with_timeout_runs_virtual_time(void**) {
    EmuBus bus;
    EmuPort a(bus), b(bus);
    Frame f;
    assert_int_equal(b.receive(f, 5 * rt::kMillisecond), RxStatus::kTimeout);
    assert_int_equal(bus.now(), 5 * rt::kMillisecond);
    a.send(mk(0x10, 2));
    assert_int_equal(b.receive(f, rt::kSecond), RxStatus::kFrame);
    assert_int_equal(bus.now(), 5 * rt::kMillisecond + 75'000);  // 47 + 16 + 12 stuff = 75 bits
}

static void exact_stuffing_model(void**) {
    EmuBus::Config cfg;
    cfg.worst_case_stuffing = false;
    EmuBus bus(cfg);
    EmuPort a(bus), b(bus);
    a.send(mk(0, 0));
    bus.advance_to(rt::kMillisecond);
    assert_int_equal(bus.stats().bits, 53);
    assert_int_equal(bus.stats().worst_case_bits, 55);
}

static void faults(void**) {
    EmuBus bus;
    EmuPort a(bus), b(bus);
    Frame f;
    FaultRule drop;
    drop.kind = FaultRule::Kind::kDrop;
    drop.id = 0x100;
    drop.mask = 0x7FF;
    drop.max_count = 1;
    assert_true(bus.add_fault(drop));
    a.send(mk(0x100, 1, 7));
    a.send(mk(0x100, 1, 8));
    a.send(mk(0x101, 1, 9));
    bus.advance_to(rt::kMillisecond);
    assert_int_equal(b.receive(f, 0), RxStatus::kFrame);
    assert_int_equal(f.data[0], 8);
    assert_int_equal(b.receive(f, 0), RxStatus::kFrame);
    assert_int_equal(f.id, 0x101);
    assert_int_equal(bus.stats().dropped, 1);
    bus.clear_faults();

    FaultRule corrupt;
    corrupt.kind = FaultRule::Kind::kCorrupt;
    corrupt.max_count = 1;
    bus.add_fault(corrupt);
    a.send(mk(0x200, 4, 0));
    bus.advance_to(bus.now() + rt::kMillisecond);
    assert_int_equal(b.receive(f, 0), RxStatus::kFrame);
    int ones = 0;
    for (int i = 0; i < 4; ++i) ones += __builtin_popcount(f.data[i]);
    assert_int_equal(ones, 1);
    bus.clear_faults();

    FaultRule delay;
    delay.kind = FaultRule::Kind::kDelay;
    delay.delay = 3 * rt::kMillisecond;
    bus.add_fault(delay);
    const rt::Nanos t0 = bus.now();
    a.send(mk(0x300, 0));
    bus.advance_to(t0 + 2 * rt::kMillisecond);
    assert_int_equal(b.receive(f, 0), RxStatus::kTimeout);
    bus.advance_to(t0 + 4 * rt::kMillisecond);
    assert_int_equal(b.receive(f, 0), RxStatus::kFrame);
    bus.clear_faults();

    FaultRule dup;
    dup.kind = FaultRule::Kind::kDuplicate;
    dup.max_count = 1;
    bus.add_fault(dup);
    a.send(mk(0x400, 2, 5));
    bus.advance_to(bus.now() + rt::kMillisecond);
    assert_int_equal(b.receive(f, 0), RxStatus::kFrame);
    assert_int_equal(b.receive(f, 0), RxStatus::kFrame);
    assert_int_equal(f.id, 0x400);
    assert_int_equal(b.receive(f, 0), RxStatus::kTimeout);
    assert_int_equal(bus.stats().duplicated, 1);
    bus.clear_faults();

    // probabilistic drop is reproducible from the seed
    FaultRule half;
    half.kind = FaultRule::Kind::kDrop;
    half.probability = 0.5;
    bus.add_fault(half);
    for (int i = 0; i < 200; ++i) {
        a.send(mk(0x10, 0));
        bus.advance_to(bus.now() + 100'000);
    }
    const auto dropped = bus.stats().dropped - 1;
    assert_true(dropped > 60 && dropped < 140);
}

static void bus_off_and_restart(void**) {
    EmuBus bus;
    EmuPort a(bus), b(bus);
    Frame f;
    a.set_bus_off();
    assert_int_equal(a.state(), BusState::kBusOff);
    assert_int_equal(a.send(mk(0x1, 0)), TxStatus::kBusOff);
    b.send(mk(0x2, 0));
    bus.advance_to(rt::kMillisecond);
    assert_int_equal(a.receive(f, 0), RxStatus::kBusOff);
    a.restart();
    assert_int_equal(a.state(), BusState::kRestarted);
    assert_int_equal(a.send(mk(0x1, 0)), TxStatus::kOk);
    assert_int_equal(a.state(), BusState::kActive);
    assert_int_equal(a.counters().bus_off_events, 1);
    a.set_down(true);
    assert_int_equal(a.state(), BusState::kDown);
    assert_int_equal(a.send(mk(0x1, 0)), TxStatus::kDown);
    assert_true(describe(BusState::kBusOff)[0] != '\0');
}

static void filters(void**) {
    EmuBus bus;
    EmuPort a(bus), b(bus);
    b.add_filter(0x000, 0x3E0, true);  // libbarrett's: everything whose FROM is not the host
    a.send(mk(0x00B, 1));
    a.send(mk(0x566, 4));
    bus.advance_to(rt::kMillisecond);
    Frame f;
    assert_int_equal(b.receive(f, 0), RxStatus::kFrame);
    assert_int_equal(f.id, 0x566);
    assert_int_equal(b.receive(f, 0), RxStatus::kTimeout);
    assert_int_equal(b.counters().rx_filtered, 1);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(bit_accounting),     cmocka_unit_test(arbitration_and_timing),
        cmocka_unit_test(receive_with_timeout_runs_virtual_time),
        cmocka_unit_test(exact_stuffing_model), cmocka_unit_test(faults),
        cmocka_unit_test(bus_off_and_restart), cmocka_unit_test(filters),
        cmocka_unit_test(wire_log_times_and_sliding_window),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
