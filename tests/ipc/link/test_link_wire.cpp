// Wire format v3: round trips, the exact bytes of docs/protocol.md, and every structural reject.
#include "tests/support/cmocka.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "ipc/link/wire.hpp"

using namespace teleop::link;

namespace {

Packet sample_command() {
    Packet p;
    p.header.kind = Kind::kData;
    p.header.role = Role::kMaster;
    p.header.session = 0x1122334455667788ull;
    p.header.seq = 0x0102030405060708ull;
    p.header.send_time = -2;
    p.header.echo_seq = 7;
    p.header.echo_time = 1'000'000;
    p.header.echo_hold = 250'000;
    p.command.mode = Mode::kGrasp;
    p.command.select = 0x0B;
    p.command.command = CommandKind::kIncrements;
    p.command.finger = {0.25, -0.5, 1e-6, 2.0};
    p.command.k_p = 1.0;
    p.command.lineage.grip = 5'000'000;
    p.command.lineage.command = 6'000'000;
    return p;
}

Packet sample_report() {
    Packet p;
    p.header.kind = Kind::kData;
    p.header.role = Role::kSlave;
    p.header.session = 9;
    p.header.seq = 42;
    p.report.state = SlaveState::kGrasping;
    p.report.contact = 0x05;
    p.report.force = {1.5, 0.0, 7.0};
    p.report.angle = {0.1, 0.2, 0.3, 0.4};
    p.report.k_s = 12.5;
    p.report.k_s_rel_std = 0.75;
    p.report.lineage = {5'000'000, 6'000'000, 200'000, 1'800'000, 800'000};
    return p;
}

void expect_bytes(const Bytes& b, std::size_t off, const char* hex) {
    for (std::size_t i = 0; hex[2 * i] != 0; ++i) {
        unsigned v = 0;
        std::sscanf(hex + 2 * i, "%2x", &v);
        if (b[off + i] != v) {
            print_error("byte %zu: got %02x, want %02x\n", off + i, b[off + i], v);
            fail();
        }
    }
}

}  // namespace

static void command_round_trip(void**) {
    const Packet p = sample_command();
    Bytes b;
    encode(p, b);
    Packet q;
    assert_int_equal(decode(b.data(), b.size(), &q), DecodeStatus::kOk);
    assert_int_equal(q.header.seq, p.header.seq);
    assert_int_equal(q.header.session, p.header.session);
    assert_int_equal(q.header.send_time, -2);
    assert_int_equal(q.header.echo_seq, 7);
    assert_int_equal(q.header.echo_time, 1'000'000);
    assert_int_equal(q.header.echo_hold, 250'000);
    assert_int_equal(q.command.mode, Mode::kGrasp);
    assert_int_equal(q.command.select, 0x0B);
    assert_int_equal(q.command.command, CommandKind::kIncrements);
    for (int i = 0; i < kAxes; ++i) assert_true(q.command.finger[i] == p.command.finger[i]);
    assert_true(q.command.k_p == 1.0);
    assert_true(q.command.lineage == p.command.lineage);
}

static void report_round_trip(void**) {
    const Packet p = sample_report();
    Bytes b;
    encode(p, b);
    Packet q;
    assert_int_equal(decode(b.data(), b.size(), &q), DecodeStatus::kOk);
    assert_int_equal(q.report.state, SlaveState::kGrasping);
    assert_int_equal(q.report.contact, 0x05);
    for (int i = 0; i < kFingers; ++i) assert_true(q.report.force[i] == p.report.force[i]);
    for (int i = 0; i < kAxes; ++i) assert_true(q.report.angle[i] == p.report.angle[i]);
    assert_true(q.report.k_s == 12.5);
    assert_true(q.report.k_s_rel_std == 0.75);
    assert_true(q.report.lineage == p.report.lineage);
}

static void handshake_round_trip(void**) {
    Packet p;
    p.header.kind = Kind::kHelloAck;
    p.header.role = Role::kSlave;
    p.header.seq = 1;
    for (std::size_t i = 0; i < kNonceSize; ++i) {
        p.ack.initiator[i] = static_cast<std::uint8_t>(i);
        p.ack.responder[i] = static_cast<std::uint8_t>(0xF0 + i);
    }
    Bytes b;
    encode(p, b);
    Packet q;
    assert_int_equal(decode(b.data(), b.size(), &q), DecodeStatus::kOk);
    assert_memory_equal(q.ack.initiator.data(), p.ack.initiator.data(), kNonceSize);
    assert_memory_equal(q.ack.responder.data(), p.ack.responder.data(), kNonceSize);
}

// The byte vector of docs/protocol.md's worked example.
static void command_bytes(void**) {
    Bytes b;
    encode(sample_command(), b);
    assert_int_equal(b.size(), 200);
    expect_bytes(b, 0, "544c030301000000");                  // magic, version, kind, role, flags
    expect_bytes(b, 8, "8877665544332211");                  // session
    expect_bytes(b, 16, "0807060504030201");                 // seq
    expect_bytes(b, 24, "feffffffffffffff");                 // send_time = -2 ns
    expect_bytes(b, 32, "0700000000000000");                 // echo_seq
    expect_bytes(b, 40, "40420f0000000000");                 // echo_time = 1e6 ns
    expect_bytes(b, 48, "90d0030000000000");                 // echo_hold = 250000 ns
    expect_bytes(b, 56, "020b000000000000");                 // mode, select, kind, reserved
    expect_bytes(b, 64, "000000000000d03f");                 // F1 = 0.25
    expect_bytes(b, 72, "000000000000e0bf");                 // F2 = -0.5
    expect_bytes(b, 80, "8dedb5a0f7c6b03e");                 // F3 = 1e-6
    expect_bytes(b, 88, "0000000000000040");                 // spread = 2.0
    expect_bytes(b, 96, "000000000000f03f");                 // k_p = 1.0
    expect_bytes(b, 104, "404b4c0000000000");                // lineage: grip = 5e6 ns
    expect_bytes(b, 112, "808d5b0000000000");                // lineage: command = 6e6 ns
    for (std::size_t i = 120; i < 200; ++i) assert_int_equal(b[i], 0);  // zero padding, no tag yet
}

static void report_bytes(void**) {
    Bytes b;
    encode(sample_report(), b);
    expect_bytes(b, 0, "544c030302000000");
    expect_bytes(b, 56, "0305000000000000");                 // state, contact
    expect_bytes(b, 64, "000000000000f83f");                 // force F1 = 1.5
    expect_bytes(b, 80, "0000000000001c40");                 // force F3 = 7.0
    expect_bytes(b, 120, "0000000000002940");                // K_s = 12.5
    expect_bytes(b, 128, "000000000000e83f");                // K_s relative std = 0.75
    expect_bytes(b, 136, "404b4c0000000000");                // lineage: grip = 5e6 ns
    expect_bytes(b, 144, "808d5b0000000000");                // lineage: command = 6e6 ns
    expect_bytes(b, 152, "400d030040771b0000350c00");        // slave control, CAN, slave report (u32 ns)
    for (std::size_t i = 164; i < 200; ++i) assert_int_equal(b[i], 0);
}

static void rejects_length_magic_version(void**) {
    Bytes b;
    encode(sample_command(), b);
    Packet q;
    assert_int_equal(decode(b.data(), b.size() - 1, &q), DecodeStatus::kMalformed);
    assert_int_equal(decode(b.data(), 0, &q), DecodeStatus::kMalformed);
    std::uint8_t big[kPacketSize + 1] = {};
    std::memcpy(big, b.data(), b.size());
    assert_int_equal(decode(big, sizeof big, &q), DecodeStatus::kMalformed);
    Bytes c = b;
    c[0] ^= 1;
    assert_int_equal(check_header(c.data(), c.size()), DecodeStatus::kMalformed);
    c = b;
    c[2] = 1;  // version 1: its report carried a confidence where 2 carries K_s's relative std
    assert_int_equal(check_header(c.data(), c.size()), DecodeStatus::kWrongVersion);
    c[2] = 2;  // version 2: no lineage, 168 bytes
    assert_int_equal(check_header(c.data(), c.size()), DecodeStatus::kWrongVersion);
    c = b;
    c[3] = 4;  // unknown kind
    assert_int_equal(check_header(c.data(), c.size()), DecodeStatus::kMalformed);
    c = b;
    c[4] = 3;  // unknown role
    assert_int_equal(check_header(c.data(), c.size()), DecodeStatus::kMalformed);
    for (std::size_t off : {5u, 6u, 7u}) {
        c = b;
        c[off] = 1;
        assert_int_equal(check_header(c.data(), c.size()), DecodeStatus::kMalformed);
    }
}

static void rejects_bad_payload(void**) {
    Packet q;
    Bytes b;
    Packet p = sample_command();
    p.command.finger[2] = std::numeric_limits<double>::quiet_NaN();
    encode(p, b);
    assert_int_equal(decode(b.data(), b.size(), &q), DecodeStatus::kMalformed);
    p = sample_command();
    p.command.k_p = std::numeric_limits<double>::infinity();
    encode(p, b);
    assert_int_equal(decode(b.data(), b.size(), &q), DecodeStatus::kMalformed);
    p = sample_command();
    p.command.k_p = -1;
    encode(p, b);
    assert_int_equal(decode(b.data(), b.size(), &q), DecodeStatus::kMalformed);
    encode(sample_command(), b);
    Bytes c = b;
    c[56] = 9;  // mode out of range
    assert_int_equal(decode(c.data(), c.size(), &q), DecodeStatus::kMalformed);
    c = b;
    c[57] = 0x10;  // selection bit beyond spread
    assert_int_equal(decode(c.data(), c.size(), &q), DecodeStatus::kMalformed);
    c = b;
    c[130] = 1;  // payload padding
    assert_int_equal(decode(c.data(), c.size(), &q), DecodeStatus::kMalformed);
    c = b;
    for (int i = 16; i < 24; ++i) c[i] = 0;  // data seq 0 is never sent
    assert_int_equal(decode(c.data(), c.size(), &q), DecodeStatus::kMalformed);
    c = b;
    c[55] = 0x80;  // negative echo_hold
    assert_int_equal(decode(c.data(), c.size(), &q), DecodeStatus::kMalformed);

    Packet r = sample_report();
    r.report.k_s_rel_std = -0.5;  // a std is never negative
    encode(r, b);
    assert_int_equal(decode(b.data(), b.size(), &q), DecodeStatus::kMalformed);
    r = sample_report();
    r.report.contact = 0x08;
    encode(r, b);
    assert_int_equal(decode(b.data(), b.size(), &q), DecodeStatus::kMalformed);
    r = sample_report();
    r.report.angle[3] = -std::numeric_limits<double>::infinity();
    encode(r, b);
    assert_int_equal(decode(b.data(), b.size(), &q), DecodeStatus::kMalformed);
    encode(sample_report(), b);
    c = b;
    c[165] = 1;  // the report's padding after the lineage
    assert_int_equal(decode(c.data(), c.size(), &q), DecodeStatus::kMalformed);
}

// The lineage (docs/performance.md §1): none is all zero, a command is sent at or after the grip
// sample it was computed from; anything else is malformed.
static void rejects_bad_lineage(void**) {
    Packet q;
    Bytes b;
    Packet p = sample_command();
    p.command.lineage.command = p.command.lineage.grip - 1;
    encode(p, b);
    assert_int_equal(decode(b.data(), b.size(), &q), DecodeStatus::kMalformed);
    p = sample_command();
    p.command.lineage.grip = 0;  // no grip sample, yet a command time
    encode(p, b);
    assert_int_equal(decode(b.data(), b.size(), &q), DecodeStatus::kMalformed);
    p.command.lineage = {};
    encode(p, b);
    assert_int_equal(decode(b.data(), b.size(), &q), DecodeStatus::kOk);
    assert_int_equal(q.command.lineage.grip, 0);
    Packet r = sample_report();
    r.report.lineage = {0, 0, 0, 1, 0};  // durations without a lineage
    encode(r, b);
    assert_int_equal(decode(b.data(), b.size(), &q), DecodeStatus::kMalformed);
    encode(sample_command(), b);
    b[152] = 1;  // a command carries no slave durations: padding
    assert_int_equal(decode(b.data(), b.size(), &q), DecodeStatus::kMalformed);
}

// A late control tick (scheduled at 4 ms, run after falcon-io's 5 ms sample arrived on the other
// CPU) computes from the newer grip sample: the lineage it sends must decode. The stamps taken
// as they were ({grip, now}, before command_lineage) made the slave drop the command as malformed.
static void a_late_tick_with_a_newer_grip_sample_sends_a_valid_lineage(void**) {
    Packet q;
    Bytes b;
    Packet p = sample_command();
    const teleop::rt::Nanos tick = 4 * teleop::rt::kMillisecond, grip = 5 * teleop::rt::kMillisecond;
    p.command.lineage = {grip, tick};  // as stamped before
    encode(p, b);
    assert_int_equal(decode(b.data(), b.size(), &q), DecodeStatus::kMalformed);
    p.command.lineage = command_lineage(grip, tick);
    encode(p, b);
    assert_int_equal(decode(b.data(), b.size(), &q), DecodeStatus::kOk);
    assert_true(q.command.lineage.grip == grip && q.command.lineage.command == grip);
    assert_true(command_lineage(grip, 6 * teleop::rt::kMillisecond).command == 6 * teleop::rt::kMillisecond);  // on time: its tick
    assert_true(command_lineage(0, tick) == Lineage{});  // no grip sample yet: none
}

// Every single-bit flip anywhere in the signed part is either rejected or decodes to a packet
// whose re-encoding is exactly the flipped bytes: the codec never silently normalises input.
static void bit_flips_are_canonical(void**) {
    Bytes b;
    encode(sample_report(), b);
    for (std::size_t bit = 0; bit < kSignedSize * 8; ++bit) {
        Bytes c = b;
        c[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
        Packet q;
        if (decode(c.data(), c.size(), &q) != DecodeStatus::kOk) continue;
        Bytes again;
        encode(q, again);
        assert_memory_equal(again.data(), c.data(), kSignedSize);
    }
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(command_round_trip),   cmocka_unit_test(report_round_trip),
        cmocka_unit_test(handshake_round_trip), cmocka_unit_test(command_bytes),
        cmocka_unit_test(report_bytes),         cmocka_unit_test(rejects_length_magic_version),
        cmocka_unit_test(rejects_bad_payload),  cmocka_unit_test(rejects_bad_lineage),
        cmocka_unit_test(bit_flips_are_canonical),
        cmocka_unit_test(a_late_tick_with_a_newer_grip_sample_sends_a_valid_lineage),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
