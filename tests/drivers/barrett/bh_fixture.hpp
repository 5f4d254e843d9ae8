// Shared set-up for the hand suites: an emulated bus, the emulated hand, the driver's port.
#pragma once

#include <memory>
#include <string>

#include "drivers/barrett/hand.hpp"
#include "drivers/can/emu_bus.hpp"
#include "drivers/can/emu_port.hpp"
#include "drivers/hand_emu/hand_emu.hpp"

namespace bh_test {

struct Rig {
    teleop::can::EmuBus bus;
    teleop::can::EmuPort host;
    teleop::hand_emu::HandEmu hand;
    teleop::barrett::Hand driver;
    teleop::can::EmuBusStep bus_step{bus};

    explicit Rig(const teleop::hand_emu::HandEmuConfig& hc = {}, teleop::barrett::HandConfig dc = {})
        : bus(), host(bus), hand(bus, hc), driver(host, std::move(dc)) {
        host.add_filter(0x000, 0x3E0, true);  // everything not sent by a host (FROM != 0)
    }
    // One lockstep tick, as a lockstep runner would call the two steps: the bus (and the hand on
    // it) runs up to t, then the driver.
    void tick(teleop::rt::Nanos t) {
        teleop::rt::Step* steps[] = {&bus_step, &driver};
        for (teleop::rt::Step* s : steps) s->step(t);
    }
};

}  // namespace bh_test
