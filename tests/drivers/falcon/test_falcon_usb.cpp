// USB seam and FTDI layer: the emulated backend's host-side rules, FTDI divisors and modem words,
// status-byte stripping, the boot/normal mode register sequences as the emulated chip sees them.
#include <cmath>
#include <cstring>

#include "drivers/falcon/ftdi.hpp"
#include "drivers/falcon_emu/falcon_emulator.hpp"
#include "drivers/usb/emulated_device.hpp"
#include "drivers/usb/libusb_device.hpp"
#include <libusb-1.0/libusb.h>
#include <set>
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

static void emulator_survives_garbage_commands(void**) {
    falcon_emu::EmulatorConfig ec;
    ec.firmware_loaded = true;
    falcon_emu::FalconEmulator emu(ec);
    usb::EmulatedDevice dev(emu);
    ftdi::Ftdi f(dev);
    const char* step = "";
    assert_int_equal(static_cast<int>(f.enter_normal_mode(dev.now() + rt::kSecond, step)), 0);
    std::uint32_t x = 99;
    std::uint8_t junk[200];
    for (auto& b : junk) {
        x = x * 1664525u + 1013904223u;
        b = static_cast<std::uint8_t>(x >> 24);
    }
    junk[50] = '<';  // a frame start in the middle of the garbage
    assert_int_equal(static_cast<int>(f.write(junk, sizeof junk, dev.now() + rt::kSecond)), 0);
    assert_true(emu.counters().bad_command_bytes > 150);
    Command c;
    c.motor = {100, -200, 300};
    c.leds = kLedBlue;
    Frame cmd;
    encode_command(c, cmd);
    assert_int_equal(static_cast<int>(f.write(cmd.data(), cmd.size(), dev.now() + rt::kSecond)), 0);
    assert_int_equal(emu.last_command().motor[1], -200);
    assert_int_equal(emu.leds(), kLedBlue);
    // The command watchdog: 50 ms without a command zeroes the motors.
    const rt::Nanos t0 = dev.now();
    emu.step(t0);
    emu.step(t0 + rt::kMillisecond);
    assert_true(emu.applied_force().norm() > 0.0);
    for (int i = 2; i <= 60; ++i) emu.step(t0 + i * rt::kMillisecond);
    assert_true(emu.applied_force().norm() == 0.0);
    assert_int_equal(emu.counters().watchdog_trips, 1);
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

static void libusb_errors_all_mapped(void**) {
    const int codes[] = {LIBUSB_ERROR_IO,        LIBUSB_ERROR_INVALID_PARAM, LIBUSB_ERROR_ACCESS,
                         LIBUSB_ERROR_NO_DEVICE, LIBUSB_ERROR_NOT_FOUND,     LIBUSB_ERROR_BUSY,
                         LIBUSB_ERROR_TIMEOUT,   LIBUSB_ERROR_OVERFLOW,      LIBUSB_ERROR_PIPE,
                         LIBUSB_ERROR_INTERRUPTED, LIBUSB_ERROR_NO_MEM,      LIBUSB_ERROR_NOT_SUPPORTED,
                         LIBUSB_ERROR_OTHER};
    std::set<std::string> seen;
    for (int c : codes) {
        const std::string m = usb::libusb_error_message(c);
        assert_non_null(std::strstr(m.c_str(), libusb_error_name(c)));
        assert_true(m.size() > std::strlen(libusb_error_name(c)) + 10);  // says more than the name
        assert_true(seen.insert(m).second);
    }
    assert_non_null(std::strstr(usb::libusb_error_message(LIBUSB_ERROR_ACCESS).c_str(), "udev"));
    assert_non_null(std::strstr(usb::libusb_error_message(-999).c_str(), "-999"));
    assert_int_equal(static_cast<int>(usb::status_from_libusb_error(LIBUSB_ERROR_NO_DEVICE)), static_cast<int>(usb::Status::disconnected));
    assert_int_equal(static_cast<int>(usb::status_from_libusb_error(LIBUSB_ERROR_TIMEOUT)), static_cast<int>(usb::Status::timeout));
    assert_int_equal(static_cast<int>(usb::status_from_libusb_error(LIBUSB_ERROR_PIPE)), static_cast<int>(usb::Status::stall));
    assert_int_equal(static_cast<int>(usb::status_from_libusb_error(LIBUSB_ERROR_OVERFLOW)), static_cast<int>(usb::Status::overflow));
    assert_int_equal(static_cast<int>(usb::status_from_libusb_error(LIBUSB_ERROR_IO)), static_cast<int>(usb::Status::io_error));
    const int ts[] = {LIBUSB_TRANSFER_COMPLETED, LIBUSB_TRANSFER_ERROR, LIBUSB_TRANSFER_TIMED_OUT, LIBUSB_TRANSFER_CANCELLED,
                      LIBUSB_TRANSFER_STALL, LIBUSB_TRANSFER_NO_DEVICE, LIBUSB_TRANSFER_OVERFLOW};
    std::set<std::string> tseen;
    for (int t : ts) assert_true(tseen.insert(usb::libusb_transfer_status_message(t)).second);
    assert_int_equal(static_cast<int>(usb::status_from_transfer_status(LIBUSB_TRANSFER_NO_DEVICE)), static_cast<int>(usb::Status::disconnected));
}

static void libusb_open_without_device_is_specific(void**) {
    // No Falcon on this machine's bus (or no bus at all): either way a message naming the device.
    usb::LibusbSelector sel;
    sel.vendor_id = 0x0403;
    sel.product_id = 0xCB48;
    sel.index = 3;
    std::string err;
    auto d = usb::LibusbDevice::open(sel, err);
    if (d) return;  // a real Falcon at index 3: nothing to assert about its absence
    std::fprintf(stderr, "# %s\n", err.c_str());
    assert_true(std::strstr(err.c_str(), "0403:cb48") != nullptr || std::strstr(err.c_str(), "libusb_init") != nullptr);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(baud_divisors),
        cmocka_unit_test(emulated_device_rules),
        cmocka_unit_test(status_bytes_stripped_and_status_only_normal),
        cmocka_unit_test(emulator_survives_garbage_commands),
        cmocka_unit_test(boot_mode_registers),
        cmocka_unit_test(libusb_errors_all_mapped),
        cmocka_unit_test(libusb_open_without_device_is_specific),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
