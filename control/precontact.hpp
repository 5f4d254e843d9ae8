// The pre-contact step of §2.2 / §4.2.2 as a state machine fed once per tick (no clock):
//   idle -> approach -> contact (force at or below the 2 N cap, ~1 s) -> release
//        -> estimate_ready -> kp_set
// with aborts (no contact in time, force over the abort level, contact lost before the hold,
// estimate not converged, no release in time) into `aborted`, which leaves the constant mapping
// and names the reason. The machine decides; the caller resets the estimators on start(), feeds
// K_s, and hands kp_target to the KpScheduler when kp_changed is set.
#pragma once

#include <array>
#include <cstdint>

#include "control/config.hpp"
#include "control/kp.hpp"
#include "control/stiffness.hpp"

namespace teleop::control {

enum class PreContactState : std::uint8_t { idle, approach, contact, release, estimate_ready, kp_set, aborted };
enum class PreContactAbort : std::uint8_t {
    none, no_contact_timeout, force_over_cap, contact_lost, not_converged, release_timeout, cancelled
};

const char* to_string(PreContactState s) noexcept;
const char* to_string(PreContactAbort a) noexcept;

struct PreContactInput {
    std::array<bool, kFingers> selected{};
    std::array<bool, kFingers> in_contact{};
    std::array<double, kFingers> finger_force_n{};  // filtered (ContactDetector::filtered_torque /
                                                    // lever): one raw sample is +-0.4 N of noise
    ObjectStiffness stiffness{};  // aggregate (Eq. 6); read only on the tick that state() is
                                  // estimate_ready at, so compute it then (estimate() ~1 us/finger)
};

struct PreContactOutput {
    PreContactState state = PreContactState::idle;
    PreContactAbort abort = PreContactAbort::none;
    bool estimating = false;       // run the estimators this tick
    double force_cap_n = 0.0;      // the cap the motion mapping applies this tick
    bool kp_changed = false;       // this tick decided k_p: request kp_target
    double kp_target = 0.0;        // rad/m: variable k_p (kp_set) or the constant default
    double ks_paper = 0.0;         // the K_s that set it (kp_set only)
};

class PreContact {
public:
    PreContact(const PreContactConfig& pc, const ForceConfig& force, const MappingConfig& mapping) noexcept;

    void start() noexcept;    // arm a new pre-contact (from any state)
    void cancel() noexcept;   // operator abort: constant mapping
    PreContactOutput tick(const PreContactInput& in) noexcept;
    PreContactState state() const noexcept { return state_; }
    PreContactAbort abort_reason() const noexcept { return abort_; }

private:
    void enter(PreContactState s) noexcept;
    void fail(PreContactAbort why) noexcept;

    KpLaw law_;
    double precontact_cap_n_, grasp_cap_n_, abort_force_n_;
    long approach_ticks_, hold_ticks_, release_ticks_, grace_ticks_;
    long ramp_ticks_;
    double ramp_from_n_;
    PreContactState state_ = PreContactState::idle;
    PreContactAbort abort_ = PreContactAbort::none;
    long ticks_ = 0;         // in the current state
    long lost_ticks_ = 0;    // consecutive ticks with no selected finger in contact
    bool decided_ = false;   // kp_changed pending for this tick
    double kp_target_, ks_paper_ = 0.0;
};

}  // namespace teleop::control
