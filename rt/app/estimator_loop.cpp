#include "rt/app/estimator_loop.hpp"

#include "control/stiffness.hpp"

namespace teleop::app {

EstimatorLoop::EstimatorLoop(const control::ControlConfig& cfg, EstimatorSampleRing& in,
                             StiffnessRing& out) noexcept
    : mapping_(cfg.mapping),
      converged_rel_std_(cfg.estimator.converged_rel_std),
      est_{control::HcEstimator(cfg.estimator), control::HcEstimator(cfg.estimator),
           control::HcEstimator(cfg.estimator)},
      in_(in),
      out_(out) {}

void EstimatorLoop::feed(const EstimatorSample& s) noexcept {
    ++counters_.samples;
    if (s.precontact_serial != serial_) {  // a new object: theta(0), R(0) again (issue: reset per object)
        serial_ = s.precontact_serial;
        for (auto& e : est_) e.reset();
        touched_ = {};
        ++counters_.resets;
    }
    if (!s.estimating) return;
    for (int i = 0; i < kFingers; ++i) {
        const auto u = static_cast<std::size_t>(i);
        const bool contact = (s.in_contact >> i) & 1u;
        if (contact && !est_[u].in_contact()) {
            est_[u].begin_contact(s.contact_angle[u]);
            touched_[u] = true;
        } else if (!contact && est_[u].in_contact()) {
            est_[u].end_contact();
        }
        est_[u].tick(s.angle[u], s.torque[u]);
    }
}

void EstimatorLoop::step(rt::Nanos) noexcept {
    EstimatorSample s;
    bool fed = false;
    while (in_.try_pop(s)) {
        feed(s);
        fed = true;
    }
    // without new samples neither the updates nor the object changed: skip the three estimate()s
    if (published_ && !fed) return;

    std::uint64_t updates = 0;
    std::array<control::HcEstimate, kFingers> e;
    for (int i = 0; i < kFingers; ++i) {
        e[static_cast<std::size_t>(i)] = est_[static_cast<std::size_t>(i)].estimate();
        updates += static_cast<std::uint64_t>(e[static_cast<std::size_t>(i)].updates);
    }
    if (published_ && updates == updates_seen_ && serial_ == published_serial_) return;  // nothing new
    published_ = true;
    updates_seen_ = updates;
    published_serial_ = serial_;

    const control::ObjectStiffness ks = control::aggregate_stiffness(e, touched_, mapping_);  // Eq. (6)
    StiffnessReport r;
    r.precontact_serial = serial_;
    r.valid = ks.valid ? 1 : 0;
    r.fingers = static_cast<std::uint8_t>(ks.fingers);
    r.ks_si = ks.ks_si;
    r.ks_paper = ks.ks_paper;
    r.rel_std = ks.rel_std;
    r.confidence = ks.valid ? control::stiffness_confidence(ks.rel_std, converged_rel_std_) : 0.0;
    for (int i = 0; i < kFingers; ++i) {
        r.k[static_cast<std::size_t>(i)] = e[static_cast<std::size_t>(i)].stiffness;
        r.n[static_cast<std::size_t>(i)] = e[static_cast<std::size_t>(i)].n;
    }
    if (!out_.try_push(r)) ++counters_.reports_dropped;
}

}  // namespace teleop::app
