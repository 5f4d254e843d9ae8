// Firmware loader against the emulated Falcon: success, already running, a corrupt file (never
// sent), a handshake needing retries, echo mismatch / loss, a device that never answers, a
// disconnect mid-download. Every failure must name its step (and chunk/byte).
#include <cstring>
#include <string>

#include "drivers/falcon/boot_table.hpp"
#include "drivers/falcon/firmware_loader.hpp"
#include "drivers/falcon_emu/falcon_emulator.hpp"
#include "drivers/usb/emulated_device.hpp"
#include "tests/drivers/falcon/synthetic_firmware.hpp"
// cmocka.h defines macros that clash with Eigen: include it last.
#include "tests/support/cmocka.hpp"

using namespace teleop;
using namespace teleop::falcon;
using falcon::testing::synthetic_boot_table;
using falcon::testing::TempFile;

static bool contains(const std::string& s, const char* part) {
    if (s.find(part) != std::string::npos) return true;
    std::fprintf(stderr, "message: %s\n(missing \"%s\")\n", s.c_str(), part);
    return false;
}

static LoaderConfig quick(const std::string& path) {
    LoaderConfig c;
    c.firmware_path = path;
    return c;
}

static void valid_synthetic_table(void**) {
    const auto img = synthetic_boot_table();
    BootTableInfo info;
    assert_true(validate_boot_table(img.data(), img.size(), info).empty());
    assert_int_equal(info.entry_point, 0x3F8002);
    assert_int_equal(info.blocks, 3);
    assert_int_equal(info.data_words, 4200);
}

static void corrupt_tables_rejected(void**) {
    BootTableInfo info;
    auto img = synthetic_boot_table();
    auto bad = img;
    bad[0] = 0xAB;
    assert_true(contains(validate_boot_table(bad.data(), bad.size(), info), "expected 0x08AA"));
    bad = img;
    bad.resize(bad.size() - 2);  // terminator missing
    assert_true(contains(validate_boot_table(bad.data(), bad.size(), info), "no terminating zero block"));
    bad = img;
    bad.resize(1000);  // cut inside block 1
    assert_true(contains(validate_boot_table(bad.data(), bad.size(), info), "block 1 (byte 22): claims 2000 words"));
    bad = img;
    bad.resize(bad.size() - 1);
    assert_true(contains(validate_boot_table(bad.data(), bad.size(), info), "odd length"));
    bad = img;
    bad.push_back(0x12);
    bad.push_back(0x34);
    assert_true(contains(validate_boot_table(bad.data(), bad.size(), info), "after the terminating block"));
    bad = img;
    bad[22 + 2] = 0x40;  // block 1 address MSW 0x40: past 22 bits
    assert_true(contains(validate_boot_table(bad.data(), bad.size(), info), "22-bit"));
    bad.assign(img.begin(), img.begin() + 10);
    assert_true(contains(validate_boot_table(bad.data(), bad.size(), info), "reserved"));
    assert_true(contains(validate_boot_table(nullptr, 0, info), "empty"));
    const auto none = synthetic_boot_table({});
    assert_true(contains(validate_boot_table(none.data(), none.size(), info), "no data blocks"));
}

static void load_succeeds_and_probe_skips_reload(void**) {
    const auto img = synthetic_boot_table();
    TempFile file(img);
    falcon_emu::FalconEmulator emu;
    usb::EmulatedOpener opener(emu);
    std::unique_ptr<usb::Device> dev;
    LoadReport r = FirmwareLoader(opener, quick(file.path)).run(dev);
    assert_true(r.ok);
    assert_true(r.downloaded);
    assert_int_equal(r.attempts, 1);
    assert_true(r.message.empty());
    assert_non_null(dev.get());
    assert_true(emu.firmware_running());
    assert_int_equal(emu.boot_rom().entry_point(), 0x3F8002);
    assert_int_equal(emu.boot_rom().blocks(), 3);
    assert_int_equal(emu.boot_rom().download_bytes(), static_cast<long>(img.size()));
    // normal mode was left behind
    assert_int_equal(emu.ftdi().registers().baud_divisor, ftdi::kDivisorNormal);
    assert_int_equal(emu.ftdi().registers().latency_ms, 1);
    // ≈8.5 kB at 142.9 kbaud: the download took the better part of a virtual second
    assert_true(emu.now() > 500 * rt::kMillisecond && emu.now() < 5 * rt::kSecond);
    dev.reset();
    // The firmware is kept until power-off: a second start only probes.
    r = FirmwareLoader(opener, quick(file.path)).run(dev);
    assert_true(r.ok);
    assert_false(r.downloaded);
    assert_int_equal(emu.boot_rom().downloads_started(), 1);
    // After a power cycle it must load again.
    dev.reset();
    emu.power_cycle();
    r = FirmwareLoader(opener, quick(file.path)).run(dev);
    assert_true(r.ok && r.downloaded);
    assert_int_equal(emu.boot_rom().downloads_started(), 2);
}

static void corrupt_file_never_sent(void**) {
    auto img = synthetic_boot_table();
    img[1] = 0x09;  // key 0x09AA
    TempFile file(img);
    falcon_emu::FalconEmulator emu;
    usb::EmulatedOpener opener(emu);
    std::unique_ptr<usb::Device> dev;
    const LoadReport r = FirmwareLoader(opener, quick(file.path)).run(dev);
    assert_false(r.ok);
    assert_int_equal(static_cast<int>(r.failed_step), static_cast<int>(LoadStep::validate));
    assert_true(contains(r.message, file.path.c_str()));
    assert_true(contains(r.message, "0x09AA"));
    assert_null(dev.get());
    assert_int_equal(opener.opens(), 0);  // not a byte went to the device
    assert_int_equal(emu.ftdi().counters().control_requests, 0);
    // A missing file, too.
    const LoadReport m = FirmwareLoader(opener, quick("/nonexistent/nvent_firmware.bin")).run(dev);
    assert_false(m.ok);
    assert_true(contains(m.message, "cannot open firmware file"));
    assert_int_equal(opener.opens(), 0);
}

static void no_file_and_no_firmware(void**) {
    falcon_emu::FalconEmulator emu;
    usb::EmulatedOpener opener(emu);
    std::unique_ptr<usb::Device> dev;
    const LoadReport r = FirmwareLoader(opener, quick("")).run(dev);
    assert_false(r.ok);
    assert_int_equal(static_cast<int>(r.failed_step), static_cast<int>(LoadStep::probe));
    assert_true(contains(r.message, "nvent_firmware.bin"));
    // With the firmware already running, no file is needed.
    falcon_emu::EmulatorConfig ec;
    ec.firmware_loaded = true;
    falcon_emu::FalconEmulator running(ec);
    usb::EmulatedOpener o2(running);
    const LoadReport ok = FirmwareLoader(o2, quick("")).run(dev);
    assert_true(ok.ok);
    assert_false(ok.downloaded);
    dev.reset();  // the handle must not outlive its emulator
}

static void handshake_needs_retries(void**) {
    TempFile file(synthetic_boot_table());
    falcon_emu::FalconEmulator emu;
    emu.boot_faults().ignore_handshakes = 7;
    usb::EmulatedOpener opener(emu);
    std::unique_ptr<usb::Device> dev;
    const LoadReport r = FirmwareLoader(opener, quick(file.path)).run(dev);
    assert_true(r.ok);
    assert_int_equal(r.attempts, 1);  // retried within the handshake, no re-open
    assert_int_equal(emu.boot_faults().ignore_handshakes, 0);
    assert_int_equal(emu.boot_rom().handshakes_answered(), 1);
    // Without a powered hub the answer can come after far more bytes than 7 (fact sheet §9).
    falcon_emu::FalconEmulator noisy;
    noisy.boot_faults().handshake_junk = 150;
    usb::EmulatedOpener o2(noisy);
    const LoadReport r2 = FirmwareLoader(o2, quick(file.path)).run(dev);
    assert_true(r2.ok);
    assert_int_equal(r2.attempts, 1);
    dev.reset();
}

static void echo_mismatch_named_and_retried(void**) {
    const auto img = synthetic_boot_table();
    TempFile file(img);
    {  // persistent fault: every attempt fails at the same byte
        falcon_emu::FalconEmulator emu;
        emu.boot_faults().corrupt_echo_at = 62 * 2 + 44;  // chunk 3, byte 44
        emu.boot_faults().echo_fault_downloads = 100;
        usb::EmulatedOpener opener(emu);
        LoaderConfig c = quick(file.path);
        c.attempts = 3;
        std::unique_ptr<usb::Device> dev;
        const LoadReport r = FirmwareLoader(opener, c).run(dev);
        assert_false(r.ok);
        assert_int_equal(static_cast<int>(r.failed_step), static_cast<int>(LoadStep::download));
        assert_int_equal(r.chunk, 3);
        assert_int_equal(r.byte, 44);
        assert_int_equal(r.attempts, 3);
        assert_int_equal(opener.opens(), 3);  // closed and re-opened between attempts
        assert_true(contains(r.message, "echo mismatch in chunk 3 of 137 at byte 44"));
        assert_true(contains(r.message, "attempt 3 of 3"));
        char sent[48];
        std::snprintf(sent, sizeof sent, "sent 0x%02X, echoed 0x%02X", img[168], img[168] ^ 1);
        assert_true(contains(r.message, sent));
        assert_false(emu.firmware_running());
    }
    {  // a one-off fault: the second attempt succeeds
        falcon_emu::FalconEmulator emu;
        emu.boot_faults().corrupt_echo_at = 44;
        emu.boot_faults().echo_fault_downloads = 1;
        usb::EmulatedOpener opener(emu);
        std::unique_ptr<usb::Device> dev;
        const LoadReport r = FirmwareLoader(opener, quick(file.path)).run(dev);
        assert_true(r.ok);
        assert_int_equal(r.attempts, 2);
        assert_int_equal(opener.opens(), 2);
        assert_true(emu.firmware_running());
    }
}

static void lost_echo_byte_times_out(void**) {
    TempFile file(synthetic_boot_table());
    falcon_emu::FalconEmulator emu;
    emu.boot_faults().drop_echo_at = 61;  // last byte of chunk 1: nothing shifts in behind it
    emu.boot_faults().echo_fault_downloads = 100;
    usb::EmulatedOpener opener(emu);
    LoaderConfig c = quick(file.path);
    c.attempts = 2;
    std::unique_ptr<usb::Device> dev;
    const LoadReport r = FirmwareLoader(opener, c).run(dev);
    assert_false(r.ok);
    assert_int_equal(r.chunk, 1);
    assert_int_equal(r.byte, 61);
    assert_true(contains(r.message, "only 61 of 62 echo bytes"));
    // A byte lost inside a chunk shifts the rest: it shows up as a mismatch further on.
    falcon_emu::FalconEmulator emu2;
    emu2.boot_faults().drop_echo_at = 200;
    emu2.boot_faults().echo_fault_downloads = 100;
    usb::EmulatedOpener o2(emu2);
    const LoadReport m = FirmwareLoader(o2, c).run(dev);
    assert_false(m.ok);
    assert_int_equal(m.chunk, 4);
    assert_true(contains(m.message, "echo mismatch in chunk 4"));
}

static void device_never_answers(void**) {
    TempFile file(synthetic_boot_table());
    falcon_emu::FalconEmulator emu;
    emu.boot_faults().mute = true;
    usb::EmulatedOpener opener(emu);
    LoaderConfig c = quick(file.path);
    c.attempts = 2;
    std::unique_ptr<usb::Device> dev;
    const rt::Nanos t0 = emu.now();
    const LoadReport r = FirmwareLoader(opener, c).run(dev);
    assert_false(r.ok);
    assert_int_equal(static_cast<int>(r.failed_step), static_cast<int>(LoadStep::handshake));
    assert_true(contains(r.message, "no \"\\nD,\\r\" answer"));
    assert_true(contains(r.message, "100 tries"));
    assert_true(contains(r.message, "power supply"));
    assert_int_equal(r.attempts, 2);
    // 2 attempts × 100 tries × 100 ms of virtual waiting, give or take a latency period
    assert_true(emu.now() - t0 >= 19 * rt::kSecond && emu.now() - t0 <= 22 * rt::kSecond);
}

static void disconnect_mid_download(void**) {
    TempFile file(synthetic_boot_table());
    falcon_emu::FalconEmulator emu;
    emu.link_faults().unplug_after_outs = 40;  // a handful of chunks in
    usb::EmulatedOpener opener(emu);
    std::unique_ptr<usb::Device> dev;
    const LoadReport r = FirmwareLoader(opener, quick(file.path)).run(dev);
    assert_false(r.ok);
    assert_int_equal(static_cast<int>(r.failed_step), static_cast<int>(LoadStep::open));
    assert_true(contains(r.message, "unplugged"));
    assert_null(dev.get());
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(valid_synthetic_table),
        cmocka_unit_test(corrupt_tables_rejected),
        cmocka_unit_test(load_succeeds_and_probe_skips_reload),
        cmocka_unit_test(corrupt_file_never_sent),
        cmocka_unit_test(no_file_and_no_firmware),
        cmocka_unit_test(handshake_needs_retries),
        cmocka_unit_test(echo_mismatch_named_and_retried),
        cmocka_unit_test(lost_echo_byte_times_out),
        cmocka_unit_test(device_never_answers),
        cmocka_unit_test(disconnect_mid_download),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
