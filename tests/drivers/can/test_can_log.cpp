// candump -l log lines: byte-exact formatting, parsing of candump's own output (and rejects),
// the SPSC writer, and the replay onto the emulated bus.
#include <cstdio>
#include <cstring>
#include <string>
#include <unistd.h>

#include "drivers/can/can_log.hpp"
#include "drivers/can/emu_port.hpp"
#include "drivers/can/replay.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/temp_file.hpp"

using namespace teleop;
using namespace teleop::can;

namespace {
Frame mk(std::uint32_t id, std::initializer_list<int> bytes) {
    Frame f;
    f.id = id;
    f.dlc = static_cast<std::uint8_t>(bytes.size());
    int i = 0;
    for (int b : bytes) f.data[i++] = static_cast<std::uint8_t>(b);
    return f;
}
std::string line(const Frame& f, rt::Nanos t) {
    char buf[96];
    const std::size_t n = format_line(f, t, "can0", buf, sizeof buf);
    return std::string(buf, n);
}
}  // namespace

static void format_vectors(void**) {
    const rt::Nanos t = 1436509052 * rt::kSecond + 249713 * rt::kMicrosecond + 999;
    assert_string_equal(line(mk(0x00B, {0xB0, 0, 0xA0, 0x86, 1, 0}), t).c_str(),
                        "(1436509052.249713) can0 00B#B000A0860100\n");
    assert_string_equal(line(mk(0x405, {0x30}), 250 * rt::kMicrosecond).c_str(), "(0000000000.000250) can0 405#30\n");
    assert_string_equal(line(mk(0x123, {}), 0).c_str(), "(0000000000.000000) can0 123#\n");
    assert_string_equal(line(mk(0x12345678 | kEffFlag, {0x11}), 0).c_str(), "(0000000000.000000) can0 12345678#11\n");
    Frame rtr = mk(0x123, {});
    rtr.id |= kRtrFlag;
    assert_string_equal(line(rtr, 0).c_str(), "(0000000000.000000) can0 123#R\n");
    assert_string_equal(line(mk(kErrFlag | 0x40, {0, 0, 0, 0, 0, 0, 0, 0}), 0).c_str(),
                        "(0000000000.000000) can0 20000040#0000000000000000\n");
    char small[10];
    assert_int_equal(format_line(mk(0x1, {1}), 0, "can0", small, sizeof small), 0);
}

static void parse_candump_lines(void**) {
    LogEntry e;
    const char* a = "(1436509052.249713) vcan0 044#2A366C2BBA\n";
    assert_int_equal(parse_line(a, std::strlen(a), e), ParseStatus::kOk);
    assert_int_equal(e.t, 1436509052 * rt::kSecond + 249713 * rt::kMicrosecond);
    assert_string_equal(e.ifname, "vcan0");
    assert_int_equal(e.f.id, 0x044);
    assert_int_equal(e.f.dlc, 5);
    assert_int_equal(e.f.data[4], 0xBA);
    const char* b = "(1.000001) can1 1ABCDEF0#1122.3344";  // canplayer allows '.' between bytes
    assert_int_equal(parse_line(b, std::strlen(b), e), ParseStatus::kOk);
    assert_true(e.f.is_extended());
    assert_int_equal(e.f.raw_id(), 0x1ABCDEF0);
    assert_int_equal(e.f.dlc, 4);
    const char* c = "(1.000001) can0 7FF#R";
    assert_int_equal(parse_line(c, std::strlen(c), e), ParseStatus::kOk);
    assert_true(e.f.is_remote());
    const char* err = "(1.000001) can0 20000004#0004000000000000";
    assert_int_equal(parse_line(err, std::strlen(err), e), ParseStatus::kOk);
    assert_true(e.f.is_error());
    struct Bad {
        const char* s;
        ParseStatus want;
    } bad[] = {
        {"", ParseStatus::kBlank},
        {"1436509052.249713 can0 044#00", ParseStatus::kBadTimestamp},
        {"(1436509052.2497) can0 044#00", ParseStatus::kBadTimestamp},
        {"(1.000000) can0 44#00", ParseStatus::kBadId},
        {"(1.000000) can0 800#00", ParseStatus::kBadId},
        {"(1.000000) can0 044#0", ParseStatus::kBadData},
        {"(1.000000) can0 044#001122334455667788", ParseStatus::kBadData},
        {"(1.000000) can0 044#zz", ParseStatus::kBadData},
        {"(1.000000) can0 044##311223344", ParseStatus::kCanFd},
        {"(1.000000) ", ParseStatus::kBadInterface},
        // seconds past int64 nanoseconds (once a signed overflow; fuzz_canlog's regression input)
        {"(127334280000.000300) can0 16B#0100", ParseStatus::kBadTimestamp},
        {"(9223372036.000000) can0 16B#0100", ParseStatus::kBadTimestamp},
    };
    for (const Bad& x : bad) assert_int_equal(parse_line(x.s, std::strlen(x.s), e), x.want);
    const char nul_in_name[] = "(1.000000) \0can0 044#00";  // once stored as an empty name
    assert_int_equal(parse_line(nul_in_name, sizeof nul_in_name - 1, e), ParseStatus::kBadInterface);
    const char* rtr = "(1.000000) can0 123#R3";  // a remote frame's DLC survives a log round trip
    assert_int_equal(parse_line(rtr, std::strlen(rtr), e), ParseStatus::kOk);
    assert_int_equal(e.f.dlc, 3);
    assert_string_equal(line(e.f, rt::kSecond).c_str(), "(0000000001.000000) can0 123#R3\n");
    const char* last = "(9223372035.999999) can0 16B#0100";  // the largest time that fits
    assert_int_equal(parse_line(last, std::strlen(last), e), ParseStatus::kOk);
    assert_int_equal(e.t, 9223372035LL * rt::kSecond + 999999 * rt::kMicrosecond);
    // round trip
    const Frame f = mk(0x5C3, {0x80, 0x12, 0x34});
    const std::string l = line(f, 12345 * rt::kMicrosecond);
    assert_int_equal(parse_line(l.data(), l.size(), e), ParseStatus::kOk);
    assert_true(e.f == f);
    assert_int_equal(e.t, 12345 * rt::kMicrosecond);
}

static void writer_ring(void**) {
    test::TempFile file("test_can_log");
    assert_true(file.ok());
    const char* path = file.path();
    const int fd = file.release_fd();
    {
        LogWriter w(fd, "can0", 256);  // small ring: overflow is counted, never blocks
        for (int i = 0; i < 20; ++i) w.append(mk(0x405, {0x30}), i * rt::kMillisecond);
        assert_true(w.dropped() > 0);
        const std::uint64_t kept = w.lines();
        assert_true(w.flush());
        for (int i = 0; i < 3; ++i) w.append(mk(0x00B, {1, 2}), rt::kSecond);
        assert_true(w.flush());
        assert_int_equal(w.lines(), kept + 3);
    }
    FILE* in = std::fopen(path, "r");
    assert_non_null(in);
    char buf[128];
    int n = 0;
    LogEntry e;
    while (std::fgets(buf, sizeof buf, in)) {
        assert_int_equal(parse_line(buf, std::strlen(buf), e), ParseStatus::kOk);
        ++n;
    }
    std::fclose(in);
    assert_true(n >= 6);
    std::string err;
    assert_null(LogWriter::open("/nonexistent-dir/x.log", "can0", &err).get());
    assert_true(err.find("/nonexistent-dir/x.log") != std::string::npos);
}

static void replay_onto_emulated_bus(void**) {
    EmuBus bus;
    EmuPort listener(bus);
    const std::string text =
        "(1000.000000) can0 405#30\n"
        "garbage line\n"
        "(1000.000500) can0 563#81234506789A\n"
        "(1000.000600) can0 20000040#0000000000000000\n"
        "(1000.002000) can1 00B#B000A0860100\n"
        "\n"
        "(1000.003000) can0 5C6#99000008\n";
    std::string err;
    auto r = LogReplay::from_text(bus, text, &err);
    assert_non_null(r.get());
    assert_int_equal(r->frames(), 4);
    assert_int_equal(r->skipped_lines(), 1);
    assert_int_equal(r->error_frames(), 1);
    assert_true(r->first_problem().find("line 2") != std::string::npos);
    r->only_interface("can0");
    r->start(5 * rt::kMillisecond);
    Frame f;
    assert_int_equal(listener.receive(f, 10 * rt::kMillisecond), RxStatus::kFrame);
    assert_int_equal(f.id, 0x405);
    assert_int_equal(bus.now(), 5 * rt::kMillisecond + 65'000);  // logged time + wire time
    assert_int_equal(listener.receive(f, 10 * rt::kMillisecond), RxStatus::kFrame);
    assert_int_equal(f.id, 0x563);
    assert_int_equal(f.dlc, 6);
    assert_int_equal(bus.now(), 5 * rt::kMillisecond + 500'000 + 115'000);
    assert_int_equal(listener.receive(f, 10 * rt::kMillisecond), RxStatus::kFrame);
    assert_int_equal(f.id, 0x5C6);  // can1's frame was skipped
    assert_int_equal(listener.receive(f, 10 * rt::kMillisecond), RxStatus::kTimeout);
    assert_int_equal(r->sent(), 3);
    assert_null(LogReplay::from_text(bus, "nothing here\n", &err).get());
    assert_true(err.find("no CAN frames") != std::string::npos);
}

static void random_lines_never_crash(void**) {
    std::uint64_t x = 12345;
    auto next = [&] {
        x ^= x << 13, x ^= x >> 7, x ^= x << 17;
        return x;
    };
    const char alphabet[] = "()0123456789.#RabcdefABCDEF can0vx\t\n-";
    int ok = 0;
    for (int i = 0; i < 20000; ++i) {
        char buf[64];
        const std::size_t n = next() % sizeof buf;
        for (std::size_t k = 0; k < n; ++k) buf[k] = alphabet[next() % (sizeof alphabet - 1)];
        if (i % 3 == 0 && n > 20) std::memcpy(buf, "(1.000000) can0 ", 16);
        if (i % 3 == 1 && n > 20) std::memcpy(buf, "(1.000000) can0 5A6#", 20);
        LogEntry e;
        const ParseStatus s = parse_line(buf, n, e);
        if (s == ParseStatus::kOk) {
            ++ok;
            assert_true(e.f.dlc <= 8);
        }
    }
    print_message("%d of 20000 random lines parsed\n", ok);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(format_vectors), cmocka_unit_test(parse_candump_lines),
        cmocka_unit_test(writer_ring),    cmocka_unit_test(replay_onto_emulated_bus),
        cmocka_unit_test(random_lines_never_crash),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
