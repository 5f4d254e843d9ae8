// Per-finger online Hunt-Crossley estimator: F = k*x^n + lambda*x^n*x_dot (Eq. 4), x the joint
// angle past the contact angle [rad], F the joint torque [N*m] (§4.2.2), theta = [k, lambda]
// by the RLS of Eq. (5) on a 10 ms step fed from the 1 kHz loop.
//
// Beyond the paper (docs/estimator.md has the reasoning and the figures):
// - each 10 ms step feeds Eq. (5) the mean of its ten samples (unbiased: the model is linear in
//   theta), which is what reaches 5 % at the strain-gauge noise;
// - a bank of Eq. (5) filters, one per grid value of either the contact angle (default: the
//   threshold fires well past the true touch) or the exponent n, all fed the same samples; the
//   least residual (data) cost wins, refined by a parabola through the neighbours' costs;
// - on the first touch the last replay_ticks samples are fed from a history ring, a few per tick;
// - a relative standard deviation from the covariance and the residual (and the bank's cost
//   curvature), a confidence and a converged flag.
#pragma once

#include <array>
#include <cstdint>

#include "control/config.hpp"
#include "control/rls.hpp"
#include "control/velocity.hpp"

namespace teleop::control {

// The one confidence law (slave's estimator, its K_s report, the master's view): 1 at a perfect
// estimate, 0.5 at the converged threshold, -> 0 as the relative std grows.
inline double stiffness_confidence(double rel_std, double converged_rel_std) noexcept {
    const double ratio = rel_std / converged_rel_std;
    return 1.0 / (1.0 + ratio * ratio);
}

struct HcEstimate {
    double k = 0.0;            // N*m/rad^n
    double lambda = 0.0;       // N*m*s/rad^(n+1)
    double n = 0.0;
    double k_rel_std = 1e9;    // 1-sigma relative standard deviation of k (covariance + residual)
    double k_secant = 0.0;     // N*m/rad: secant stiffness tau_ref/x* at the configured tau_ref
    double k_secant_rel_std = 1e9;
    double stiffness = 0.0;    // the configured measure (k or k_secant): the finger's value for Eq. (6)
    double stiffness_rel_std = 1e9;
    double n_std = 0.0;        // 1-sigma of n (0 when n is fixed)
    double contact_angle = 0.0;  // rad, x = 0 of the estimate (given, or estimated by the bank)
    double onset_std = 0.0;      // 1-sigma of contact_angle (0 when given)
    double residual_rms = 0.0; // N*m, RMS a-posteriori residual per update
    int updates = 0;
    bool at_grid_edge = false; // the cost minimum sits on the edge of the bank grid (n or onset)
    bool converged = false;    // this finger alone: stiffness_rel_std <= target_rel_std (and usable)
    // Enough to enter Eq. (6): min_updates, a positive stiffness, an interior bank minimum and a
    // 1-sigma within kUsableFactor x target_rel_std. The object's K_s is judged on the mean
    // (aggregate_stiffness), not finger by finger: docs/estimator.md "Confidence and the converged flag".
    bool usable = false;
    double target_rel_std = 0.0;  // EstimatorConfig::converged_rel_std, the bar Eq. (6)'s mean must pass
    double confidence = 0.0;   // 1 / (1 + (stiffness_rel_std / converged_rel_std)^2), 0.5 at the threshold
};

enum class TickStatus : std::uint8_t {
    idle,               // not in contact
    bad_input,          // non-finite angle or torque: dropped, counted
    skipped_small_x,    // x below x_min (x ~ 0 guard)
    skipped_unloading,  // x_dot below -unload_velocity
    accumulating,       // sample taken, step not complete
    updated,            // Eq. (5) ran this tick
    rejected,           // the update would have produced a non-finite state: dropped, counted
};

struct EstimatorCounters {
    std::uint64_t updates = 0;
    std::uint64_t bad_input = 0;
    std::uint64_t skipped_small_x = 0;
    std::uint64_t skipped_unloading = 0;
    std::uint64_t windup_limited = 0;
    std::uint64_t numeric_rejects = 0;
    std::uint64_t contacts = 0;
    std::uint64_t replayed = 0;        // samples fed on a later tick than they arrived on (the
                                       // first-touch history and its catch-up)
};

// A finger whose own 1-sigma is more than this many times the convergence bar has too little data
// to count (it touched briefly); one that close to the bar counts, and the mean decides.
inline constexpr double kUsableFactor = 3.0;

class HcEstimator {
public:
    // cfg must pass validate(); the constructor takes what it needs and never allocates after.
    explicit HcEstimator(const EstimatorConfig& cfg) noexcept;

    // New object: theta(0), R(0), costs and counters' per-object state back to the start.
    void reset() noexcept;
    // The finger touched; x is measured from contact_angle [rad] from now on. Only the first call
    // after reset() sets the origin (same object, same contact angle).
    void begin_contact(double contact_angle) noexcept;
    void end_contact() noexcept;
    bool in_contact() const noexcept { return in_contact_; }

    // Every 1 kHz tick, in contact or not: joint angle [rad] and joint torque [N*m] of this finger.
    // Returns the status of the last sample processed (the backlog of a first touch included).
    TickStatus tick(double joint_angle, double joint_torque) noexcept;

    HcEstimate estimate() const noexcept;
    const EstimatorCounters& counters() const noexcept { return counters_; }
    int bank_size() const noexcept { return m_; }

private:
    void feed(double x, double x_dot, double torque) noexcept;
    bool run_step() noexcept;
    TickStatus process(double joint_angle, double x_dot, double joint_torque) noexcept;

    struct Past {
        double angle, x_dot, torque;
    };

    EstimatorConfig cfg_;
    int m_;
    std::array<Rls2, kMaxBank> bank_{};
    std::array<double, kMaxBank> n_{};
    std::array<double, kMaxBank> offset_{};  // member j's contact angle: contact_angle_ - offset_[j]
    bool onset_bank_ = false;
    double axis_step_ = 0.0;                 // grid step of the bank's axis (n or offset)
    std::array<Eigen::Vector2d, kMaxBank> mu_sum_{};
    double phi_sum_ = 0.0;
    int samples_ = 0;       // samples in the current step
    int step_ticks_ = 0;    // in-contact ticks in the current step
    WindowSlope velocity_;
    std::array<Past, kMaxReplay> history_{};
    std::uint64_t total_ = 0;   // samples ever written to history_
    std::uint64_t cursor_ = 0;  // next sample to process
    std::uint64_t stop_ = 0;    // end of the last contact (the backlog is fed up to here)
    double contact_angle_ = 0.0;
    bool in_contact_ = false;
    bool has_contact_angle_ = false;
    EstimatorCounters counters_{};
};

}  // namespace teleop::control
