// The slave's estimator loop: one Hunt-Crossley RLS estimator per finger (Eqs. 4-5), fed every
// 1 kHz sample the control loop forwards while the master's mode is pre-contact, and the object
// stiffness K_s of Eq. (6) sent back whenever a new estimate exists. It runs below the device and
// link loops: an estimator update must never delay a CAN set-point.
#pragma once

#include <array>

#include "control/config.hpp"
#include "control/hc_estimator.hpp"
#include "rt/app/messages.hpp"
#include "rt/step.hpp"

namespace teleop::app {

struct EstimatorLoopCounters {
    std::uint64_t samples = 0;
    std::uint64_t resets = 0;
    std::uint64_t reports_dropped = 0;
};

class EstimatorLoop final : public rt::Step {
public:
    EstimatorLoop(const control::ControlConfig& cfg, EstimatorSampleRing& in, StiffnessRing& out) noexcept;

    void step(rt::Nanos now) noexcept override;
    const EstimatorLoopCounters& counters() const noexcept { return counters_; }
    const control::HcEstimator& finger(int i) const noexcept { return est_[static_cast<std::size_t>(i)]; }

private:
    void feed(const EstimatorSample& s) noexcept;

    control::MappingConfig mapping_;
    double converged_rel_std_;
    std::array<control::HcEstimator, kFingers> est_;
    std::array<bool, kFingers> touched_{};
    EstimatorSampleRing& in_;
    StiffnessRing& out_;
    std::uint32_t serial_ = 0;
    std::uint64_t updates_seen_ = 0;
    std::uint32_t published_serial_ = 0;
    bool published_ = false;
    EstimatorLoopCounters counters_;
};

}  // namespace teleop::app
