// The slave's emulated hand: the emulated CAN bus with the BarrettHand pucks on it, the host's
// port the real driver talks through, and the objects of a trial list the experimenter places in
// the hand (rt/world/slave_world.hpp decides when). The bus lives in its own virtual time, mapped
// onto loop time (DeviceTimeline).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "drivers/can/emu_bus.hpp"
#include "drivers/can/emu_port.hpp"
#include "drivers/hand_emu/hand_emu.hpp"
#include "rt/world/device_timeline.hpp"
#include "rt/app/object_world.hpp"
#include "rt/config/config.hpp"
#include "rt/time.hpp"

namespace teleop::world {

// Start-up: the config's emulation.objects_file loaded and its emulation.objects resolved to
// object ids (1-based positions in the file); false with *error naming the file and the key.
bool load_world_objects(const config::TeleopConfig& cfg, hand_emu::ObjectTable* table,
                        std::vector<std::uint32_t>* trials, std::string* error);

class EmulatedHand final : public app::ObjectWorld {
public:
    // trials: object ids in `objects`, one per pre-contact, in order.
    EmulatedHand(const hand_emu::HandEmuConfig& cfg, hand_emu::ObjectTable objects, std::vector<std::uint32_t> trials);

    can::Bus& host() noexcept { return host_; }
    // Bus time for loop time `now` (the offset is fixed on the first call).
    rt::Nanos bus_time(rt::Nanos now) noexcept { return timeline_.map(now, bus_.now()); }
    // Runs the bus and the pucks on it up to bus time t.
    void advance(rt::Nanos t) noexcept { bus_.advance_to(t); }
    // The experimenter: serial k (1, 2, ...) places objects[k-1]; past the end, no object. An
    // object chosen by command (place_next) takes the place of the next one, once.
    void place(std::uint32_t serial) noexcept;
    // ObjectWorld: the experimenter's "object NAME" command (hand-io thread, like place()).
    bool place_next(const char* name) noexcept override;
    // The experimenter replaces what is in the (open) hand by object `id` now (SlaveWorld::swap_object).
    void swap_to(std::uint32_t id) noexcept;
    std::uint8_t placed_object() const noexcept override { return static_cast<std::uint8_t>(object_); }
    std::uint8_t next_object() const noexcept override { return static_cast<std::uint8_t>(next_); }
    std::uint32_t placed_serial() const noexcept { return serial_; }
    std::uint32_t object() const noexcept { return object_; }  // id of the object in the hand, 0 = none
    const hand_emu::ObjectTable& objects() const noexcept { return objects_; }
    const hand_emu::HandEmu& hand() const noexcept { return hand_; }
    hand_emu::HandEmu& hand() noexcept { return hand_; }  // sensor faults are injected on its pucks
    const can::EmuBus& bus() const noexcept { return bus_; }
    // Instrumentation: every frame the bus carries from now on also goes to `tap` (nullptr: none).
    void tap(can::WireTap* tap) noexcept { bus_.set_tap(tap); }

private:
    hand_emu::ObjectTable objects_;  // before hand_: the hand points into it
    can::EmuBus bus_;
    can::EmuPort host_;
    hand_emu::HandEmu hand_;
    std::vector<std::uint32_t> trials_;
    std::uint32_t serial_ = 0;
    std::uint32_t object_ = 0;
    std::uint32_t next_ = 0;  // id chosen by command for the next placement; 0: the list's
    DeviceTimeline timeline_;
};

}  // namespace teleop::world
