// The haptic loop's end-to-end delay in lockstep (issue 16 §1), exactly, in ticks: two rigs built
// from the same spec and seed run tick by tick side by side; they stay bit-identical until, in the
// second, the operator's hand steps the grip while the fingers squeeze an object. Each stage of
// the loop (Falcon I/O -> master control -> link -> slave control -> the hand's CAN schedule ->
// finger -> strain gauge -> slave -> link -> master -> Falcon I/O) is watched in both rigs; the
// tick at which a stage's output first differs is when the step reached it. The delay is the
// ticks from the encoders first reporting the step (the driver's FK position differs) to the
// force handed to the Falcon first differing: the force command that reflects the contact the
// step changed, leaving for the Falcon. No wall clock anywhere.
#pragma once

#include <array>
#include <string>

#include "rt/world/lockstep_rig.hpp"

namespace teleop::world {

// The stages in loop order, each named by the value the probe compares.
enum class HapticStage : int {
    kGripSample,     // falcon-io: the driver's FK z from the encoders (GripSample)
    kMasterCommand,  // master-link: the finger targets sent (Eq. 11)
    kSlaveCommand,   // slave-link: the command the slave's endpoint holds
    kSlaveSetpoint,  // slave-link: the guarded set-points for the hand (HandSetpoint)
    kFingerAngle,    // hand: the link angle in the emulated physics (CAN SET P -> puck servo)
    kStrain,         // hand: the joint torque the strain gauge measures (physics)
    kHandSample,     // hand-io: the strain reading in the driver's sample (CAN GET SG reply)
    kMasterReport,   // master-link: the finger forces the slave's report carried
    kMasterForce,    // master-link: the Falcon force computed (Eq. 12), into the force ring
    kFalconForce,    // falcon-io: the force command handed to the driver for the Falcon
    kCount
};
constexpr int kHapticStages = static_cast<int>(HapticStage::kCount);
const char* to_string(HapticStage s) noexcept;

struct HapticDelaySpec {
    RigSpec rig;                       // both rigs; objects default to the tennis ball, one trial
    std::uint64_t runner_seed = 42;    // both LockstepRunners (equal-priority order)
    double step_z_m = -0.001;          // the grip's step along z: -z opens the hand, always followed
                                       // (closing may be held: the force cap, the coordination)
    double trigger_force_n = 1.0;      // step once the felt force exceeds this with F1-F3 in contact
    rt::Nanos limit = 30 * rt::kSecond;  // virtual time to reach the trigger
    int max_ticks = 100;               // after the step, to see the force change
};

struct HapticDelayResult {
    bool ok = false;
    std::string error;
    rt::Nanos step_at = 0;           // the release time of the tick the hand stepped in (tick 0)
    std::array<int, kHapticStages> first{};  // per stage: ticks after the step to the first difference
    // From the encoders reporting the step (first[kGripSample]: the grip's mechanism and the
    // encoders' resolution set when, the world's share) to the force leaving (first[kFalconForce]).
    int delay_ticks = -1;
    // The lineage (docs/performance.md §1) of the force the second rig wrote at first[kFalconForce]:
    // the grip sample it names and its delay, as the running system measures it without a twin.
    app::HapticLineage lineage{};
    int lineage_grip_tick = -1;  // the tick of the grip sample it names (falcon-io's, after the step)
    int lineage_ticks = -1;      // lineage.total in ticks
    // The same, from the link's sequence numbers instead of the stamps: the strain reading that
    // first shows the step answers the newest set-points sent before its GET SG: those of the
    // step's first set-point tick if that was the hand's even tick (F1's slot, GET SG the next
    // tick), else those of the tick after (its F1 slot; F2/F3's went after that tick's GET SG).
    // They follow the command the slave held then, named_seq; the master sends one command a
    // tick, from that tick's grip sample, and step_seq is the first that changed, so the grip
    // sample named is first[kGripSample] + (named_seq - step_seq).
    bool setpoint_even = false;
    std::uint64_t step_seq = 0, named_seq = 0;
    double period_ms = 1.0;
    double delay_ms() const noexcept { return delay_ticks * period_ms; }
};

HapticDelayResult measure_haptic_delay(const HapticDelaySpec& spec);

}  // namespace teleop::world
