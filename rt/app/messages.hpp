// What the loops of one box hand each other through SPSC rings. Plain, trivially copyable values
// in SI units; each type names its producer and consumer loop.
#pragma once

#include <array>
#include <cstdint>

#include "ipc/spsc_ring.hpp"
#include "control/hand_shape.hpp"
#include "rt/time.hpp"

namespace teleop::app {

using control::kAxes;
using control::kFingers;

// Bit i set for finger i: the finger masks of the wire and of telemetry.
inline std::uint8_t finger_bits(const std::array<bool, kFingers>& on) noexcept {
    std::uint8_t bits = 0;
    for (int i = 0; i < kFingers; ++i)
        if (on[static_cast<std::size_t>(i)]) bits |= static_cast<std::uint8_t>(1u << i);
    return bits;
}

// Slave: hand I/O loop -> control loop, every tick.
struct HandSample {
    rt::Nanos t = 0;
    std::array<double, kAxes> angle{};       // rad
    std::array<double, kFingers> torque{};   // N·m, strain gauge through the calibration
    std::uint8_t torque_valid = 0;           // bit i: finger i's torque is a measurement
    std::uint8_t hand_state = 0;             // barrett::HandState
    std::uint8_t fault = 0;                  // non-zero: the driver reported a fault
    // the driver's sensor checks so far (barrett::HandCounters): gauge freezes, encoder jumps
    std::array<std::uint64_t, kFingers> strain_stuck{};
    std::array<std::uint64_t, kAxes> position_jumps{};
};

enum class HandAction : std::uint8_t { kFollow, kHold, kIdle };

// Slave: control loop -> hand I/O loop, every tick.
struct HandSetpoint {
    HandAction action = HandAction::kHold;
    std::array<double, kAxes> target{};      // rad, used with kFollow
};

// Slave: control loop -> estimator loop, every tick (the estimator needs every 1 kHz sample).
struct EstimatorSample {
    std::array<double, kFingers> angle{};
    std::array<double, kFingers> torque{};
    std::array<double, kFingers> contact_angle{};
    std::uint8_t in_contact = 0;             // bit i
    std::uint8_t estimating = 0;             // the master's mode is pre-contact
    std::uint32_t precontact_serial = 0;     // a change (a new pre-contact) resets the estimators
};

// Slave: estimator loop -> control loop, when it changes.
struct StiffnessReport {
    std::uint32_t precontact_serial = 0;
    std::uint8_t valid = 0;
    std::uint8_t fingers = 0;                // N of Eq. (6)
    double ks_si = 0.0;
    double ks_paper = 0.0;
    double rel_std = 1e9;
    double confidence = 0.0;                 // [0, 1], 0.5 at the converged threshold
    std::array<double, kFingers> k{};        // per finger, the configured measure
    std::array<double, kFingers> n{};
};

// Master: Falcon I/O loop -> control loop, every tick.
struct GripSample {
    rt::Nanos t = 0;
    std::array<double, 3> position{};        // m, Falcon frame
    std::uint8_t buttons = 0;                // kButton* mask
    std::uint8_t homed = 0;
    std::uint8_t valid = 0;                  // FK converged, no fault
    std::uint8_t fault = 0;                  // falcon::Fault, 0: none
};

// Master: control loop -> Falcon I/O loop, every tick.
struct ForceCommand {
    std::array<double, 3> force{};           // N, Falcon frame
};

// The rings between the loops: sized to ride out a stalled consumer for the times given.
using HandSampleRing = ipc::SpscRing<HandSample, 256>;  // 256 ms of hand ticks
using HandSetpointRing = ipc::SpscRing<HandSetpoint, 64>;
using EstimatorSampleRing = ipc::SpscRing<EstimatorSample, 512>;
using StiffnessRing = ipc::SpscRing<StiffnessReport, 16>;
using GripRing = ipc::SpscRing<GripSample, 64>;
using ForceRing = ipc::SpscRing<ForceCommand, 64>;

// Drains a ring and keeps the newest item: loops that only need the latest value use this.
template <class Ring, class T>
bool latest(Ring& ring, T& out) noexcept {
    bool got = false;
    while (ring.try_pop(out)) got = true;
    return got;
}

}  // namespace teleop::app
