// The libusb backend end to end: FalconDriver over usb::LibusbDevice, libusb over umockdev's
// usbdevfs emulation, the emulated Falcon behind it (usbfs_bridge.hpp). Firmware download,
// normal-mode I/O, selection by serial and index, disconnect. The suite re-executes itself
// under umockdev-wrapper (LD_PRELOAD of libumockdev-preload) when started without it.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "drivers/falcon/falcon_driver.hpp"
#include "drivers/usb/libusb_device.hpp"
#include "tests/drivers/falcon/synthetic_firmware.hpp"
#include "tests/drivers/falcon/usbfs_bridge.hpp"
// cmocka.h defines macros that clash with Eigen: include it last.
#include "tests/support/cmocka.hpp"

using namespace teleop;
using namespace teleop::falcon;
using namespace teleop::falcon::testing;

namespace {

UmockdevApi g_api;
const char* kSerial = "FTB3FALC";

struct World {
    std::mutex mu;
    falcon_emu::FalconEmulator emu;
    UsbfsBridge bridge{g_api, emu, mu, kSerial};
    std::string error;
    World() { error = bridge.install(); }
};

FalconConfig driver_config(const std::string& fw) {
    FalconConfig c;
    c.loader.firmware_path = fw;
    c.loader.probe_rounds = 2;
    c.loader.probe_timeout = 100 * rt::kMillisecond;
    // umockdev forwards every ioctl over a socket to its handler thread: a round trip is far
    // slower than on a real bus, so the tick's I/O budget is widened (nothing here is paced).
    c.io_budget = 50 * rt::kMillisecond;
    return c;
}

}  // namespace

static void enumerate_and_select(void**) {
    World w;
    assert_string_equal(w.error.c_str(), "");
    usb::LibusbSelector sel;
    std::string err;
    auto d = usb::LibusbDevice::open(sel, err);
    if (!d) std::fprintf(stderr, "# %s (unknown ioctls %lu, last 0x%lx)\n", err.c_str(), w.bridge.unknown_ioctls, w.bridge.last_unknown);
    assert_non_null(d.get());
    d.reset();
    sel.serial = kSerial;
    d = usb::LibusbDevice::open(sel, err);
    if (!d) std::fprintf(stderr, "# %s (unknown ioctls %lu, last 0x%lx)\n", err.c_str(), w.bridge.unknown_ioctls, w.bridge.last_unknown);
    assert_non_null(d.get());
    d.reset();
    sel.serial = "NOPE";
    assert_null(usb::LibusbDevice::open(sel, err).get());
    std::fprintf(stderr, "# %s\n", err.c_str());
    assert_non_null(std::strstr(err.c_str(), "serial 'NOPE' (found: FTB3FALC)"));
    sel.serial.clear();
    sel.index = 1;
    assert_null(usb::LibusbDevice::open(sel, err).get());
    assert_non_null(std::strstr(err.c_str(), "only 1"));
}

static void firmware_load_and_run_over_libusb(void**) {
    World w;
    assert_string_equal(w.error.c_str(), "");
    TempFile fw(synthetic_boot_table());
    usb::LibusbOpener opener(usb::LibusbSelector{});
    FalconDriver driver(opener, driver_config(fw.path));
    const std::string e = driver.start();
    if (!e.empty()) std::fprintf(stderr, "# %s\n", e.c_str());
    assert_string_equal(e.c_str(), "");
    assert_true(driver.load_report().downloaded);
    {
        std::lock_guard<std::mutex> lock(w.mu);
        assert_true(w.emu.firmware_running());
        assert_int_equal(w.emu.boot_rom().entry_point(), 0x3F8002);
        assert_int_equal(w.emu.ftdi().registers().baud_divisor, ftdi::kDivisorNormal);
    }
    // 1 kHz-style ticks on the real clock (not paced: as fast as libusb round trips go).
    int fresh = 0;
    for (int i = 0; i < 300; ++i) {
        const rt::Nanos now = real_now();
        {
            std::lock_guard<std::mutex> lock(w.mu);
            w.emu.step(now);
        }
        driver.step(now);
        if (driver.sample().fresh) {
            ++fresh;
            std::lock_guard<std::mutex> lock(w.mu);
            for (std::size_t k = 0; k < 3; ++k) assert_int_equal(driver.sample().encoders[k], w.emu.encoders()[k]);
        }
    }
    const FalconCounters& n = driver.counters();
    std::fprintf(stderr, "# %d of 300 ticks got their reply (missed %llu, extra %llu, write errors %llu); %lu URBs\n",
                 fresh, static_cast<unsigned long long>(n.missed_replies), static_cast<unsigned long long>(n.extra_replies),
                 static_cast<unsigned long long>(n.write_errors), w.bridge.urbs);
    std::fprintf(stderr, "# IN packets %llu, status-only %llu\n",
                 static_cast<unsigned long long>(driver.ftdi_counters().in_packets),
                 static_cast<unsigned long long>(driver.ftdi_counters().status_only_packets));
    // Every tick either got its reply or counted a miss; on an idle machine all 300 get one, but
    // each ioctl crosses a socket to umockdev's thread, so a loaded machine may miss a few.
    assert_int_equal(static_cast<std::uint64_t>(fresh) + n.missed_replies, 300);
    assert_true(fresh >= 150);
    assert_int_equal(static_cast<int>(driver.sample().fault), static_cast<int>(Fault::none));
    {
        std::lock_guard<std::mutex> lock(w.mu);
        assert_int_equal(w.emu.leds(), kLedRed);  // not homed yet: red, homing mode
        assert_true(w.emu.last_command().homing_mode);
    }
    // Cable pulled: libusb reports NO_DEVICE, the driver latches a clear fault.
    {
        std::lock_guard<std::mutex> lock(w.mu);
        w.emu.unplug();
    }
    driver.step(real_now());
    std::fprintf(stderr, "# %s\n", driver.fault_message());
    assert_int_equal(static_cast<int>(driver.sample().fault), static_cast<int>(Fault::disconnected));
    assert_non_null(std::strstr(driver.fault_message(), "disconnected"));
    driver.stop();
}

int main(int argc, char** argv) {
    (void)argc;
    const char* pre = std::getenv("LD_PRELOAD");
    if (pre == nullptr || std::strstr(pre, "libumockdev-preload") == nullptr) {
        // ASan must come first in the library list; the preload goes in front of it on purpose.
        const char* asan = std::getenv("ASAN_OPTIONS");
        std::string opts = std::string(asan ? asan : "") + (asan && *asan ? ":" : "") + "verify_asan_link_order=0";
        setenv("ASAN_OPTIONS", opts.c_str(), 1);
        char self[4096];
        const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
        if (n > 0) self[n] = '\0';
        char* args[] = {const_cast<char*>("umockdev-wrapper"), n > 0 ? self : argv[0], nullptr};
        execvp("umockdev-wrapper", args);
        std::fprintf(stderr, "test_falcon_umockdev: cannot run umockdev-wrapper (%s); install Debian's umockdev "
                     "(listed in tools/deps.sh)\n", std::strerror(errno));
        return 1;
    }
    const std::string e = g_api.load();
    if (!e.empty()) {
        std::fprintf(stderr, "test_falcon_umockdev: %s; install libumockdev0 (Debian umockdev)\n", e.c_str());
        return 1;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(enumerate_and_select),
        cmocka_unit_test(firmware_load_and_run_over_libusb),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
