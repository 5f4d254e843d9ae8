// The slave's last line of defence for finger force (paper §2.2, §3.1, §3.3, Eq. (12)'s 15 N): every
// tick it turns the master's command into the set-points the hand may have, whatever the master
// sent. Pure and allocation-free; the slave's control step feeds it the measured angles and the
// filtered forces, and sends what it returns. In order, per axis (F1-F3, spread):
//   reject   a non-finite target or k_p (or k_p <= 0): the whole command is refused, the axes hold
//            their applied set-point (and the rules below still apply to that);
//   range    the target is clamped to the joint's range;
//   rate     it moves at most max_rate*dt from the applied set-point (the puck's servo and the
//            physics cannot follow faster); a finger closes slower still as its force nears the cap,
//            so that the force the filter and the servo have not yet caught up with stays small;
//   force    the cap in force (pre-contact cap, grasp cap, never above the 15 N clamp): a set-point
//            never goes beyond the measured angle plus the drive's compliance at the cap (where the
//            drive sits when the finger pushes with the cap); at or over the cap by the filtered
//            force, not beyond the applied one either, and clearly over it, behind in proportion,
//            the measured angle moved back by the link's recession over its age (it backs off).
//            At once: pulling back is never rate limited, it is the safe direction;
//   coordination  a finger in contact while another selected one is not holds its set-point (§3.3).
// Each intervention is counted by kind. docs/mapping.md "The slave's guard" has the figures.
#pragma once

#include <array>
#include <cstdint>

#include "control/hand_shape.hpp"

namespace teleop::control {

inline constexpr int kGuardAxes = 4;  // F1 F2 F3 spread
inline constexpr int kSpreadAxis = 3;

struct FingerGuardConfig {
    double tick_s = 1e-3;
    std::array<double, kGuardAxes> q_min{0.0, 0.0, 0.0, 0.0};             // rad
    std::array<double, kGuardAxes> q_max{2.443, 2.443, 2.443, 3.1416};    // rad, 140 deg / 180 deg
    std::array<double, kGuardAxes> max_rate{2.45, 2.45, 2.45, 4.38};      // rad/s
    double precontact_cap_n = 2.0;   // §2.2
    double grasp_cap_n = 7.0;        // §3.1
    double finger_clamp_n = 15.0;    // Eq. (12): F_si < 15 N, the ceiling of every cap
    // Closing near the cap: at most (cap - F) / approach_n_s_per_rad rad/s, never below creep_rate.
    // approach_n_s_per_rad = K * L: a fingertip stiffness K [N/rad] the finger may meet and the lag
    // L [s] between the true force and the filtered one the guard sees plus the servo's response.
    // L is a 1 kHz figure: the filter counts ticks, so at a 10 ms period its lag is ~10x. There this
    // rule only slows closing; the position bound below holds the cap (docs/mapping.md "The cap at
    // every loop period").
    double approach_n_s_per_rad = 1.5;  // K = 100 N/rad, L = 15 ms
    double creep_rate = 0.05;           // rad/s
    // rad of drive (worm output) ahead of the measured link angle per N at the fingertip: lever /
    // drive stiffness. At the cap a finger's set-point goes no further than angle + cap * this.
    // 0 = the measured angle itself (stricter, but the finger then chatters off and on the cap).
    double compliance_rad_per_n = kFingerLeverM / kDriveStiffnessNmPerRad;  // the wiring sets it
    // Over cap + noise_margin_n (by the filtered force) the set-point aims overcap_gain N below the
    // cap per N of excess, so a finger far over its cap (a mode flip, a stiffer drive than modelled)
    // comes down within tens of ms. The margin is ~2 sigma of the filtered force's noise, so a finger
    // holding at the cap is not jolted by noise.
    double noise_margin_n = 0.3;
    double overcap_gain = 2.0;
};

struct GuardCommand {
    bool precontact = false;                       // the master's mode: the pre-contact cap applies
    std::array<double, kGuardAxes> target{};       // rad, the master's absolute targets
    double k_p = 0.0;                              // rad/m, only checked
    std::array<bool, 3> may_close{true, true, true};  // coordination (§3.3)
};

struct GuardReadings {
    std::array<double, kGuardAxes> angle{};  // rad, measured
    std::array<double, 3> force{};           // N, filtered F_si (NaN counts as at the cap)
};

struct GuardCounters {
    std::uint64_t rejected = 0;      // commands refused: NaN/inf target or k_p
    std::uint64_t range = 0;         // axis-ticks clamped to the joint range
    std::uint64_t rate = 0;          // axis-ticks slowed by the rate limit (incl. near the cap)
    std::uint64_t force_cap = 0;     // finger-ticks a closing target was held at the force cap
    std::uint64_t coordination = 0;  // finger-ticks a closing target waited for the others
};

class FingerGuard {
public:
    explicit FingerGuard(const FingerGuardConfig& cfg) noexcept : cfg_(cfg) {}

    // Start (or a new session): the applied set-points become the measured angles, in range.
    void reset(const std::array<double, kGuardAxes>& angle) noexcept;
    // One tick: the set-points to send.
    const std::array<double, kGuardAxes>& step(const GuardCommand& cmd, const GuardReadings& in) noexcept;

    const std::array<double, kGuardAxes>& applied() const noexcept { return applied_; }
    const GuardCounters& counters() const noexcept { return counters_; }
    const FingerGuardConfig& config() const noexcept { return cfg_; }
    double cap(bool precontact) const noexcept;  // N, the cap in force for the mode

private:
    double guard_finger(int i, double t, double cap, const GuardCommand& cmd, const GuardReadings& in) noexcept;

    FingerGuardConfig cfg_;
    std::array<double, kGuardAxes> applied_{};
    std::array<double, kGuardAxes> angle_1_{}, angle_2_{};  // the measured angles 1 and 2 ticks ago
    int history_ = 0;
    GuardCounters counters_;
};

}  // namespace teleop::control
