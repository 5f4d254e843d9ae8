// What the loops of one box hand each other through SPSC rings. Plain, trivially copyable values
// in SI units; each type names its producer and consumer loop.
#pragma once

#include <array>
#include <cstdint>

#include "ipc/link/wire.hpp"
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

// The haptic lineage on the slave (docs/performance.md §1): the master's stamps (link::Lineage)
// with the slave's own times, its loop clock, while they travel from the command to the report.
struct SlaveLineage {
    link::Lineage master;         // grip and command; zero: none
    rt::Nanos command_in = 0;     // slave-link's tick that took the command
    rt::Nanos setpoint_out = 0;   // hand-io's set-point release that sent its set-points
    rt::Nanos strain_in = 0;      // hand-io's tick that collected the strain reading answering them
};

// Slave: hand I/O loop -> control loop, every tick.
struct HandSample {
    rt::Nanos t = 0;
    std::array<double, kAxes> angle{};       // rad
    std::array<double, kFingers> torque{};   // N·m, strain gauge through the calibration
    std::uint8_t torque_valid = 0;           // bit i: finger i's torque is a measurement
    std::uint8_t hand_state = 0;             // barrett::HandState
    std::uint8_t fault = 0;                  // non-zero: the driver reported a fault
    SlaveLineage lineage;                    // of the strain reading (torque): the set-point it answers
    // the driver's sensor checks so far (barrett::HandCounters): gauge freezes, encoder jumps
    std::array<std::uint64_t, kFingers> strain_stuck{};
    std::array<std::uint64_t, kAxes> position_jumps{};
    // hand-io's hand-offs so far (HandIoCounters): samples the ring refused (control did not take
    // them), set-point releases that found no new set-point from control
    std::uint64_t io_samples_dropped = 0;
    std::uint64_t io_setpoints_missed = 0;
};

enum class HandAction : std::uint8_t { kFollow, kHold, kIdle };

// Slave: control loop -> hand I/O loop, every tick.
struct HandSetpoint {
    HandAction action = HandAction::kHold;
    std::array<double, kAxes> target{};      // rad, used with kFollow
    SlaveLineage lineage;                    // master stamps, command_in (kFollow; none otherwise)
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

// The haptic delay of one force written to the Falcon, from its lineage, in the master's clock
// (docs/performance.md §1): total = the force's write tick - the grip sample's tick, and its
// stages, which sum to it. The two link hops are one figure: their sum is exact without the
// boxes' clock offset (the round trip less the slave's hold), the split would need it.
struct HapticLineage {
    rt::Nanos grip = 0;            // the grip sample's stamp (falcon-io's tick); 0: no lineage this tick
    rt::Nanos total = 0;           // falcon-io's tick writing the force - grip
    rt::Nanos master_control = 0;  // grip sample -> master-link sending the command
    rt::Nanos link = 0;            // both hops: command sent -> report taken, less the slave's time
    rt::Nanos slave_control = 0;   // command taken -> set-points sent (slave's clock)
    rt::Nanos can = 0;             // set-points sent -> the strain answering them collected (CAN schedule)
    rt::Nanos slave_report = 0;    // strain collected -> report sent (slave's clock)
    rt::Nanos master_force = 0;    // report taken -> its force written to the Falcon
};

// Master: Falcon I/O loop -> control loop, every tick.
struct GripSample {
    rt::Nanos t = 0;
    std::array<double, 3> position{};        // m, Falcon frame
    std::uint8_t buttons = 0;                // kButton* mask
    std::uint8_t homed = 0;
    std::uint8_t valid = 0;                  // FK converged, no fault
    std::uint8_t fault = 0;                  // falcon::Fault, 0: none
    HapticLineage lineage;                   // of the force this tick wrote (grip 0: none)
    // falcon-io's hand-offs so far (FalconIoCounters): samples the ring refused, ticks it zeroed
    // the force for want of a fresh command
    std::uint64_t io_samples_dropped = 0;
    std::uint64_t io_force_timeouts = 0;
};

// Master: control loop -> Falcon I/O loop, every tick.
struct ForceCommand {
    std::array<double, 3> force{};           // N, Falcon frame
    link::Lineage lineage;                   // the report's the force comes from (grip 0: none)
    rt::Nanos report_in = 0;                 // master-link's tick that took that report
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
