// Test rig: the real FalconDriver on the emulated Falcon through usb::EmulatedDevice, both
// stepped in the same virtual time (emulator physics first, then the driver's I/O step).
#pragma once

#include <vector>

#include "drivers/falcon/falcon_driver.hpp"
#include "drivers/falcon_emu/falcon_emulator.hpp"
#include "drivers/usb/emulated_device.hpp"
#include "tests/drivers/falcon/synthetic_firmware.hpp"

namespace teleop::falcon::testing {

struct Rig {
    TempFile firmware{synthetic_boot_table()};
    falcon_emu::FalconEmulator emu;
    usb::EmulatedOpener opener{emu};
    FalconDriver driver;
    rt::Nanos t = 0;  // the next tick's time

    static FalconConfig config(const std::string& path) {
        FalconConfig c;
        c.loader.firmware_path = path;
        return c;
    }
    explicit Rig(const falcon_emu::EmulatorConfig& ec = {}) : emu(ec), driver(opener, config(firmware.path)) {}

    std::string start() {
        const std::string e = driver.start();
        // first tick on the next whole millisecond after start-up's virtual time
        t = (emu.now() / rt::kMillisecond + 1) * rt::kMillisecond;
        return e;
    }
    void tick() {
        emu.step(t);
        driver.step(t);
        t += rt::kMillisecond;
    }
    void run(int ticks) {
        for (int i = 0; i < ticks; ++i) tick();
    }
    // Pull the grip all the way out, push it in, return to `rest`: the homing gesture.
    void script_homing(const falcon::Vec3& rest = {0, 0, 0.11}) {
        using W = falcon_emu::HandWaypoint;
        const rt::Nanos ms = rt::kMillisecond;
        emu.script_hand({W{t, rest, 0}, W{t + 100 * ms, rest, 0}, W{t + 500 * ms, {0, 0, 0.175}, 0},
                         W{t + 650 * ms, {0, 0, 0.175}, 0}, W{t + 1150 * ms, {0, 0, 0.082}, 0},
                         W{t + 1300 * ms, {0, 0, 0.082}, 0}, W{t + 1600 * ms, rest, 0}});
    }
    bool home(int max_ticks = 3000) {
        script_homing();
        for (int i = 0; i < max_ticks; ++i) {
            tick();
            if (driver.sample().homed) {
                run(600);  // let the script bring the grip back to rest
                return true;
            }
        }
        return false;
    }
};

}  // namespace teleop::falcon::testing
