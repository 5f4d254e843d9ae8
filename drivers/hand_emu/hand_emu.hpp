// The emulated BarrettHand: four pucks (F1, F2, F3, spread; ids 11..14) on an EmuBus, each with
// its digit's physics, an optional Hunt-Crossley object in the hand, and the ground truth tests and
// the demo's scoring read (true angles, torques, contact). It lives in the bus's virtual time: its
// pucks run on 1 kHz bus timers, so stepping the bus steps the hand.
#pragma once

#include <array>
#include <cstdint>
#include <memory>

#include "drivers/can/emu_bus.hpp"
#include "drivers/hand_emu/objects.hpp"
#include "drivers/hand_emu/puck_emu.hpp"

namespace teleop::hand_emu {

struct HandEmuConfig {
    int version = 175;
    std::array<bool, 4> present{true, true, true, true};  // absent: not on the bus at all
    std::array<bool, 4> silent{false, false, false, false};
    std::array<int, 4> versions{0, 0, 0, 0};  // 0: use `version`
    std::array<double, 4> q0{0.3, 0.35, 0.4, 0.5};
    bool secondary_encoders = true;
    bool strain_gauges = true;
    bool position_bit7 = true;
    rt::Nanos reply_latency = 75 * rt::kMicrosecond;
    rt::Nanos hi_silence = 600 * rt::kMillisecond;
    rt::Nanos wake_silence = 100 * rt::kMillisecond;
    rt::Nanos auto_wake = 0;
    double drive_stiffness = 15.0;   // N·m/rad
    double breakaway_torque = 1.5;   // N·m
    const HuntCrossley* object = nullptr;  // from an ObjectTable that outlives the hand
    std::uint64_t seed = 1;
};

struct DigitTruth {
    double angle;   // inner link (spread) [rad]
    double torque;  // joint torque [N·m]
    bool in_contact;
    bool broken_away;
};

class HandEmu {
public:
    HandEmu(can::EmuBus& bus, const HandEmuConfig& cfg);
    ~HandEmu();

    // Digit d = 0..3 (F1, F2, F3, spread); nullptr when absent.
    PuckEmu* puck(int d) noexcept { return pucks_[static_cast<std::size_t>(d)].get(); }
    const PuckEmu* puck(int d) const noexcept { return pucks_[static_cast<std::size_t>(d)].get(); }
    DigitTruth truth(int d) const noexcept;
    void place_object(const HuntCrossley* o) noexcept;  // between ticks; nullptr removes it
    const HuntCrossley* object() const noexcept { return object_; }

private:
    std::array<std::unique_ptr<PuckEmu>, 4> pucks_;
    const HuntCrossley* object_ = nullptr;
};

}  // namespace teleop::hand_emu
