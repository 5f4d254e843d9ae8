// USB seam and FTDI layer: the emulated backend's host-side rules, FTDI divisors and modem words,
// status-byte stripping, the boot/normal mode register sequences as the emulated chip sees them.
#include <cmath>
#include <cstring>

#include "drivers/falcon/ftdi.hpp"
#include "drivers/falcon_emu/falcon_emulator.hpp"
#include "drivers/usb/emulated_device.hpp"
// cmocka.h defines macros that clash with Eigen: include it last.
#include "tests/support/cmocka.hpp"

using namespace teleop;
using namespace teleop::falcon;

static void baud_divisors(void**) {
    assert_true(std::fabs(ftdi::baud_from_divisor(ftdi::kDivisor9600) - 9600.0) < 1e-9);
    assert_true(std::fabs(ftdi::baud_from_divisor(ftdi::kDivisorDownload) - 3e6 / 21) < 1e-6);
    assert_true(std::fabs(ftdi::baud_from_divisor(ftdi::kDivisorNormal) - 1.5e6) < 1e-6);
    assert_true(ftdi::baud_from_divisor(0) == 3e6);
    assert_true(ftdi::baud_from_divisor(1) == 2e6);
    assert_true(std::fabs(ftdi::baud_from_divisor(0x8000 | 10) - 3e6 / 10.25) < 1e-6);
    assert_int_equal(ftdi::dtr(true), 0x0101);
    assert_int_equal(ftdi::dtr(false), 0x0100);
    assert_int_equal(ftdi::rts(false), 0x0200);
    assert_int_equal(ftdi::rts(true), 0x0202);
}

static void emulated_device_rules(void**) {
    falcon_emu::FalconEmulator emu;
    usb::EmulatedOpener opener(emu);
    std::string err;
    auto dev = opener.open(err);
    assert_non_null(dev.get());
    std::uint8_t buf[64];
    std::size_t n = 0;
    const rt::Nanos dl = dev->now() + rt::kSecond;
    assert_int_equal(static_cast<int>(dev->bulk_in(0x02, buf, sizeof buf, n, dl)), static_cast<int>(usb::Status::invalid_argument));
    assert_int_equal(static_cast<int>(dev->bulk_out(0x81, buf, 1, n, dl)), static_cast<int>(usb::Status::invalid_argument));
    assert_int_equal(static_cast<int>(dev->bulk_in(0x83, buf, sizeof buf, n, dl)), static_cast<int>(usb::Status::stall));
    assert_int_equal(static_cast<int>(dev->bulk_in(0x81, nullptr, 64, n, dl)), static_cast<int>(usb::Status::invalid_argument));
    assert_int_equal(static_cast<int>(dev->control_out(0xC0, 0, 0, 0, dl)), static_cast<int>(usb::Status::invalid_argument));
    assert_int_equal(static_cast<int>(dev->control_out(0x40, 0x42, 0, 0, dl)), static_cast<int>(usb::Status::stall));
    assert_non_null(std::strstr(dev->last_error(), "stalled"));
    emu.unplug();
    assert_false(dev->connected());
    assert_int_equal(static_cast<int>(dev->bulk_in(0x81, buf, sizeof buf, n, dl)), static_cast<int>(usb::Status::disconnected));
    assert_non_null(std::strstr(dev->last_error(), "bulk IN: device disconnected"));
    assert_null(opener.open(err).get());
    assert_non_null(std::strstr(err.c_str(), "unplugged"));
    dev.reset();
    assert_int_equal(emu.counters().closes, 1);
}

static void status_bytes_stripped_and_status_only_normal(void**) {
    falcon_emu::EmulatorConfig ec;
    ec.firmware_loaded = true;
    falcon_emu::FalconEmulator emu(ec);
    usb::EmulatedDevice dev(emu);
    ftdi::Ftdi f(dev);
    const char* step = "";
    assert_int_equal(static_cast<int>(f.enter_normal_mode(dev.now() + rt::kSecond, step)), 0);
    assert_int_equal(emu.ftdi().registers().latency_ms, 1);
    assert_int_equal(emu.ftdi().registers().baud_divisor, ftdi::kDivisorNormal);
    std::uint8_t out[62];
    std::size_t got = 99;
    // nothing pending: a status-only packet after the 1 ms latency timer
    rt::Nanos t0 = dev.now();
    assert_int_equal(static_cast<int>(f.read_packet(out, sizeof out, got, t0 + 5 * rt::kMillisecond)), 0);
    assert_int_equal(got, 0);
    assert_int_equal(dev.now() - t0, rt::kMillisecond);
    assert_int_equal(f.counters().status_only_packets, 1);
    assert_int_equal(f.modem_status(), 0x01);
    assert_int_equal(f.line_status(), 0x60);
    // a deadline shorter than the latency timer: timeout
    t0 = dev.now();
    assert_int_equal(static_cast<int>(f.read_packet(out, sizeof out, got, t0 + 500 * rt::kMicrosecond)),
                     static_cast<int>(usb::Status::timeout));
    // a command gives a 16-byte reply, status bytes stripped
    Frame cmd;
    encode_command(Command{}, cmd);
    assert_int_equal(static_cast<int>(f.write(cmd.data(), cmd.size(), dev.now() + rt::kSecond)), 0);
    assert_int_equal(static_cast<int>(f.read_packet(out, sizeof out, got, dev.now() + rt::kSecond)), 0);
    assert_int_equal(got, 16);
    Reply r;
    assert_int_equal(static_cast<int>(decode_reply(out, r)), 0);
    // too small a buffer is refused, not overrun
    assert_int_equal(static_cast<int>(f.read_packet(out, 10, got, dev.now() + rt::kSecond)),
                     static_cast<int>(usb::Status::invalid_argument));
    // the wrong baud rate: the firmware understands nothing and the chip flags framing errors
    assert_int_equal(static_cast<int>(f.set_baud_divisor(ftdi::kDivisor9600, dev.now() + rt::kSecond)), 0);
    assert_int_equal(static_cast<int>(f.write(cmd.data(), cmd.size(), dev.now() + rt::kSecond)), 0);
    assert_int_equal(static_cast<int>(f.read_packet(out, sizeof out, got, dev.now() + rt::kSecond)), 0);
    assert_int_equal(got, 0);
    assert_int_equal(f.counters().line_errors, 1);
    assert_int_equal(emu.counters().garbled_bytes, 16);
}

static void boot_mode_registers(void**) {
    falcon_emu::FalconEmulator emu;
    usb::EmulatedDevice dev(emu);
    ftdi::Ftdi f(dev);
    const char* step = "";
    assert_int_equal(static_cast<int>(f.enter_boot_mode(dev.now() + rt::kSecond, step)), 0);
    const auto& r = emu.ftdi().registers();
    assert_int_equal(r.latency_ms, 16);
    assert_int_equal(r.baud_divisor, ftdi::kDivisor9600);
    assert_true(r.dtr);
    assert_false(r.rts);
    assert_int_equal(r.data_format, ftdi::kData8N1);
    assert_int_equal(static_cast<int>(emu.boot_rom().state()), static_cast<int>(falcon_emu::BootState::wait_handshake));
    assert_int_equal(emu.ftdi().counters().purges_rx, 1);
    assert_int_equal(emu.ftdi().counters().purges_tx, 1);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(baud_divisors),
        cmocka_unit_test(emulated_device_rules),
        cmocka_unit_test(status_bytes_stripped_and_status_only_normal),
        cmocka_unit_test(boot_mode_registers),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
