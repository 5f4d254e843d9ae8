// Configuration of the control core: plain structs whose defaults are the seed paper's numbers
// (Liu, Zhang, Liu, Xu, RCIM 2018) where the paper gives one, and documented engineering choices
// where it does not. Paper units (k_p in deg/m, K_s in the paper's scale) appear only here; the
// accessors below convert to SI once, so no other file knows a paper unit.
#pragma once

#include <limits>
#include <string>

#include "control/hand_shape.hpp"

namespace teleop::control {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kRadPerDeg = kPi / 180.0;

// Where x = 0 lies (the contact angle of Eq. 4's "distance moved after it initially contacts").
enum class OnsetMode {
    given,      // the angle passed to begin_contact() (the paper: the threshold crossing)
    estimated,  // beyond the paper: a bank over offsets before that angle, least residual wins
};

// What a finger reports as its stiffness for Eq. (6).
enum class StiffnessMeasure {
    hc_k,              // the paper: the Hunt-Crossley k itself [N*m/rad^n]
    secant_at_torque,  // k_eq = tau_ref / x*, x* the penetration where the model gives tau_ref [N*m/rad]
};

// How the exponent n of the Hunt-Crossley model is obtained.
enum class ExponentMode {
    fixed,      // the paper: n is a known constant (assumed_n)
    estimated,  // beyond the paper: profile least squares over a bank of RLS filters (docs/estimator.md)
};

struct EstimatorConfig {
    double tick_rate_hz = 1000.0;        // the 1 kHz loop that feeds the estimator (§3.1)
    int update_period_ticks = 10;        // Eq. (5) step: 10 ms (§2.2) = 10 ticks
    bool average_within_step = true;     // feed Eq. (5) the mean regressor/force of the step's ticks
                                         // (false = one instantaneous sample per step, the paper
                                         // read literally; see docs/estimator.md for the figures)
    double forgetting = 1.0;             // beta in Eq. (5) (§2.2)
    double k0 = 1.0;                     // theta(0) = [1, 1] (§2.2)
    double lambda0 = 1.0;
    double p0 = 1.0e6;                   // R(0) = p0 * I: a weak prior on theta(0) (1e4 still pulled
                                         // the stiff objects k by 1-2 %, docs/estimator.md)
    double p_trace_max = 1.0e8;          // wind-up guard: never let trace(R) exceed this
    ExponentMode exponent_mode = ExponentMode::fixed;  // the paper; `estimated` goes beyond it
    double assumed_n = 1.5;              // used when fixed (Hertz; the emulator's objects)
    StiffnessMeasure measure = StiffnessMeasure::hc_k;  // Eq. (6) on k; use secant_at_torque when
                                                        // n is estimated (docs/estimator.md)
    double secant_torque = 0.08;         // N*m: tau_ref, inside every 2 N pre-contact (1.6 N at 5 cm)
    OnsetMode onset_mode = OnsetMode::estimated;
    double onset_offset_min = -0.01;     // rad, bank grid of contact angles: hint - offset; the
    double onset_offset_max = 0.08;      // threshold fires 0.02-0.06 rad past the true touch at the
    double onset_offset_step = 0.005;    // emulator's objects (docs/estimator.md)
    double n_min = 0.8;                  // bank grid when estimated
    double n_max = 2.6;
    double n_step = 0.1;
    int replay_ticks = 500;              // on the first touch, also feed the last this-many ticks:
                                         // the detector fires only once the torque is well above the
                                         // noise, past much of the loading (0 = off, the paper)
    int replay_per_tick = 24;            // history samples fed per tick on top of the current one
    int velocity_window = 10;            // ticks in the least-squares slope that gives x_dot
    double x_min = 0.005;                // rad: no update closer to the contact angle (x ~ 0 guard)
    double unload_velocity = 0.02;       // rad/s: x_dot below -this is unloading, not estimated
    int min_updates = 20;                // updates before a result may be called converged
    double converged_rel_std = 0.05;     // 1-sigma relative std of the stiffness measure at which
                                         // converged = true (95 % band about +-10 %: what a 2 N, 1 s
                                         // pre-contact gives when the touch angle is estimated too)
};

struct ContactConfig {
    int filter_window = 20;              // ticks averaged before the threshold: the strain gauges are
                                         // fresh every 2nd tick (docs/can-schedule.md), so 10 samples,
                                         // sigma/sqrt(10); at 8 the rig saw false touches (docs/teleopd.md)
    double on_torque = 0.04;             // N*m: contact when the filtered torque rises above this
    double off_torque = 0.01;            // N*m: contact lost when it falls below this (hysteresis; at
                                         // 0.02 a finger held by the coordination flickered out)
};

// Eq. (9) k_p = alpha*K_s + C, defaults Eq. (14): k_p = 1.5*(K_s - 400) + 400 = 1.5*K_s - 200.
struct MappingConfig {
    double kp_constant_deg_per_m = 400.0;   // constant mapping (§3.2)
    double alpha_deg_per_m = 1.5;           // deg/m per paper-scale stiffness unit (Eq. 14)
    double c_deg_per_m = -200.0;            // Eq. (14): 400 - 1.5*400
    double kp_min_deg_per_m = 100.0;        // clamp of the variable mapping
    double kp_max_deg_per_m = 1200.0;
    double kp_ramp_s = 0.5;                 // a k_p change is ramped over this time, between grasps
    // THE K_s conversion, the one home of its default (config key control.mapping.ks_paper_per_si):
    // paper-scale units per SI unit of the estimator's measure (hc_k: N*m/rad^1.5). Eq. (14) puts
    // the median Exp. 2 object at 400. To be set by the calibration procedure (issue 11). The
    // 400/4.2 here came from a stale copy of the objects (median (3.2 + 5.2)/2 = 4.2); today's
    // tools/deploy/objects.toml has median (3.2 + 5.6)/2 = 4.4, which this maps to 419. Kept until
    // that procedure sets it, so the figures measured with it stay comparable (docs/mapping.md).
    double ks_paper_per_si = 400.0 / 4.2;
    double spread_kp_deg_per_m = 400.0;     // Falcon x -> spread (§3.2 gives no number; same as k_p)
    double close_sign = 1.0;                // +1: Falcon +z (pushed forward) closes the fingers
    double finger_max_deg = 140.0;          // finger base joint range (§3.1)
    double spread_max_deg = 180.0;
    double max_grip_step_m = 0.005;         // a grip move larger than this in one tick (5 m/s) is a
                                            // glitch: re-anchor, move nothing

    double kp_constant() const { return kp_constant_deg_per_m * kRadPerDeg; }  // rad/m
    double kp_min() const { return kp_min_deg_per_m * kRadPerDeg; }
    double kp_max() const { return kp_max_deg_per_m * kRadPerDeg; }
    double spread_kp() const { return spread_kp_deg_per_m * kRadPerDeg; }
    double ks_to_paper(double ks_si) const { return ks_si * ks_paper_per_si; }
    double ks_from_paper(double ks_paper) const { return ks_paper / ks_paper_per_si; }
};

struct ForceConfig {
    double k_f = 0.7;                    // Eq. (12)
    double finger_force_clamp_n = 15.0;  // F_si < 15 N (§3.3)
    // Eq. (12)'s F_m is limited to this. The Falcon's own maximum (§3.1) is the driver's fact
    // (drivers/falcon/force_limit.hpp, which control/ does not include): infinity here means "the
    // device's ceiling only"; rt/config fills in that ceiling as the config key's default and
    // accepts only values up to it.
    double falcon_force_limit_n = std::numeric_limits<double>::infinity();
    double grasp_cap_n = 7.0;            // fingers stop closing at the maximum grasp force (§3.1)
    double precontact_cap_n = 2.0;       // ... and at the pre-contact force (§2.2)
    // Ticks of the moving mean of the finger forces the slave reports for Eq. (12) (the guard and
    // contact keep ContactConfig::filter_window): 10 ticks = 5 fresh strain samples, 4.5 ms of lag
    // instead of 9.5. At 20 the egg's squeeze rang and lost 35 % of its felt K_m (docs/felt.md).
    int feedback_window = 10;
};

struct PreContactConfig {
    double tick_rate_hz = 1000.0;
    double approach_timeout_s = 10.0;    // no contact within this: abort
    double hold_s = 1.0;                 // "about 1 s" of contact (§4.2.2)
    double abort_force_n = 3.0;          // finger force above this during pre-contact: abort
    double release_timeout_s = 5.0;      // contact still held this long after the hold: abort
    double contact_lost_grace_s = 0.15;  // no finger in contact for longer than this = contact lost
    // Beyond the paper: during the hold the cap rises from ramp_from_n to the 2 N cap over
    // cap_ramp_s, so every object is loaded over most of the second, not only until it reaches
    // 2 N (a stiff object got there in 0.5 s and the estimator then saw a still finger). 0 = off.
    double cap_ramp_s = 0.8;
    double ramp_from_n = 0.5;
};

struct ControlConfig {
    EstimatorConfig estimator;
    ContactConfig contact;
    MappingConfig mapping;
    ForceConfig force;
    PreContactConfig precontact;
};

// Each returns "" when the values are usable, else one message naming the field, its value and
// the accepted range.
std::string validate(const EstimatorConfig& c);
std::string validate(const ContactConfig& c);
std::string validate(const MappingConfig& c);
std::string validate(const ForceConfig& c);
std::string validate(const PreContactConfig& c);
std::string validate(const ControlConfig& c);

// Number of filters in the bank: over n when the exponent is estimated, else over the contact
// angle when the onset is estimated, else 1.
int bank_size(const EstimatorConfig& c);
inline constexpr int kMaxBank = 32;
inline constexpr int kMaxReplay = 1024;

}  // namespace teleop::control
