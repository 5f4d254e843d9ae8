// USB unplug mid-squeeze and replug (issue 15's fault matrix) on the emulated Falcon: the driver
// that saw the unplug stays latched (nothing written after the replug); the restarted program's
// new driver (teleopd exits with a device fault, systemd starts it again) on the replugged device
// pushes no force until the device reports all axes homed, whatever force the application asks.
// Two replugs: the cable alone (the DSP, on the Falcon's own supply, keeps its firmware and
// homing) and the cable with a power loss (firmware and homing lost: loaded and homed again).
#include <cmath>
#include <cstdio>
#include <cstring>

#include "tests/drivers/falcon/falcon_rig.hpp"
// cmocka.h defines macros that clash with Eigen: include it last.
#include "tests/support/cmocka.hpp"

using namespace teleop;
using namespace teleop::falcon;
using falcon::testing::Rig;

namespace {

bool zero(const Command& c) { return c.motor[0] == 0 && c.motor[1] == 0 && c.motor[2] == 0; }

// Into a squeeze, then the cable is pulled between a command and its reply.
void squeeze_then_unplug(Rig& rig) {
    assert_string_equal(rig.start().c_str(), "");
    assert_true(rig.home());
    rig.driver.set_force(Vec3(1, 0, 2));
    rig.run(5);
    assert_true(rig.emu.applied_force().norm() > 1.0);
    rig.emu.link_faults().unplug_after_outs = 1;
    rig.tick();
    assert_int_equal(static_cast<int>(rig.driver.sample().fault), static_cast<int>(Fault::disconnected));
}

// The restarted program's driver on the replugged device, asking for the squeeze's force from
// its first tick: ticks until the device first applies a force, and whether every command before
// that was zero while the device reported not homed.
struct Restart {
    int ticks_to_force = -1;
    bool forced_before_homed = false;
    bool homed_at_first_tick = false;
};
Restart restart(Rig& rig, bool script_homing) {
    FalconDriver again(rig.opener, Rig::config(rig.firmware.path));
    Restart r;
    assert_string_equal(again.start().c_str(), "");
    rt::Nanos t = (rig.emu.now() / rt::kMillisecond + 1) * rt::kMillisecond;
    if (script_homing) {
        rig.t = t;
        rig.script_homing();
    }
    for (int i = 0; i < 4000 && r.ticks_to_force < 0; ++i, t += rt::kMillisecond) {
        again.set_force(Vec3(1, 0, 2));
        rig.emu.step(t);
        again.step(t);
        if (i == 0) r.homed_at_first_tick = again.sample().homed;
        if (!zero(again.last_command())) {
            if (!again.sample().homed) r.forced_before_homed = true;
            r.ticks_to_force = i;
        }
        assert_int_equal(static_cast<int>(again.sample().fault), static_cast<int>(Fault::none));
    }
    rig.t = t;
    return r;
}

}  // namespace

// The cable alone: the first driver writes nothing more (latched, the device's watchdog zeroes
// its motors); the new one finds the firmware running and the axes still homed.
static void replug_the_cable_the_old_driver_stays_latched(void**) {
    Rig rig;
    squeeze_then_unplug(rig);
    const std::uint64_t writes = rig.driver.ftdi_counters().bytes_out;
    rig.emu.plug();
    rig.run(100);
    assert_int_equal(rig.driver.ftdi_counters().bytes_out, writes);
    assert_true(rig.emu.applied_force().norm() < 1e-12);
    const Restart r = restart(rig, false);
    std::printf("cable replugged: the old driver wrote 0 bytes after it; the new driver: homed at its first tick %s, "
                "first force after %d ticks, force before homed %s\n",
                r.homed_at_first_tick ? "yes" : "no", r.ticks_to_force, r.forced_before_homed ? "YES" : "no");
    assert_false(r.forced_before_homed);
    assert_true(r.ticks_to_force >= 0);
}

// With a power loss the device forgets firmware and homing: the new driver loads the firmware,
// and no force reaches the motors until the operator's homing gesture has homed all three axes.
static void replug_after_power_loss_no_force_until_homed(void**) {
    Rig rig;
    squeeze_then_unplug(rig);
    rig.emu.power_cycle();
    rig.emu.plug();
    const Restart r = restart(rig, true);
    std::printf("replugged after a power loss: homed at the first tick %s; first force after %d ticks (the homing "
                "gesture), force before homed %s\n",
                r.homed_at_first_tick ? "yes" : "no", r.ticks_to_force, r.forced_before_homed ? "YES" : "no");
    assert_false(r.homed_at_first_tick);
    assert_false(r.forced_before_homed);
    assert_true(r.ticks_to_force > 100);  // the gesture takes ~1.2 s before the axes home
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(replug_the_cable_the_old_driver_stays_latched),
        cmocka_unit_test(replug_after_power_loss_no_force_until_homed),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
