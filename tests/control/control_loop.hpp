// One slave+master control tick for three fingers as teleopd will wire it, minus the I/O:
// contact detection, estimators, Eq. (6) when the pre-contact machine asks, coordination,
// Eq. (11), Eq. (12), the k_p ramp, the pre-contact machine (restarted when it finishes). Used by
// bench-control (control_tick_ns) and test_ctl_noalloc.
#pragma once

#include <array>

#include "control/contact.hpp"
#include "control/force_map.hpp"
#include "control/hc_estimator.hpp"
#include "control/kp.hpp"
#include "control/motion_map.hpp"
#include "control/precontact.hpp"
#include "control/stiffness.hpp"
#include "tests/control/precontact_run.hpp"

namespace teleop::control::testdata {

struct Core {
    explicit Core(const ControlConfig& c)
        : cfg(c), est{HcEstimator{c.estimator}, HcEstimator{c.estimator}, HcEstimator{c.estimator}},
          det{ContactDetector{c.contact}, ContactDetector{c.contact}, ContactDetector{c.contact}},
          motion(c.mapping), force(c.force, c.mapping), kp(c.mapping, 1000.0), pre(c.precontact, c.force, c.mapping) {
        pre.start();
    }
    void tick(const std::array<const PreContactRun::Sample*, kFingers>& s, double grip_z) {
        PreContactInput pi;
        pi.selected = {true, true, true};
        std::array<double, kFingers> f{};
        const bool want_ks = pre.state() == PreContactState::estimate_ready;
        for (std::size_t i = 0; i < 3; ++i) {
            const auto edge = det[i].update(s[i]->torque, s[i]->angle);
            if (edge == ContactDetector::Edge::touched) {
                est[i].begin_contact(det[i].contact_angle());
                touched[i] = true;
            }
            if (edge == ContactDetector::Edge::released) est[i].end_contact();
            est[i].tick(s[i]->angle, s[i]->torque);
            pi.in_contact[i] = det[i].in_contact();
            f[i] = det[i].filtered_torque() / kLeverM;
        }
        pi.finger_force_n = f;
        if (want_ks) {
            const std::array<HcEstimate, kFingers> e{est[0].estimate(), est[1].estimate(), est[2].estimate()};
            pi.stiffness = aggregate_stiffness(e, touched, cfg.mapping);
        }
        const PreContactOutput o = pre.tick(pi);
        if (o.kp_changed) kp.request(o.kp_target);
        const Coordination co = coordinate(pi.selected, pi.in_contact);
        const double k = kp.tick(co.any_touching);
        GripInput g;
        g.z = grip_z;
        g.buttons = {false, false, false, false};
        const FingerTargets& t = motion.tick(g, k, f, co.may_close, o.force_cap_n);
        const FalconForce ff = force.tick(f);
        sink = sink + t.finger[0] + ff.fz;
        if (o.state == PreContactState::kp_set || o.state == PreContactState::aborted) {
            pre.start();
            for (auto& x : est) x.reset();
            touched = {};
        }
    }
    ControlConfig cfg;
    std::array<HcEstimator, kFingers> est;
    std::array<ContactDetector, kFingers> det;
    std::array<bool, kFingers> touched{};
    MotionMapper motion;
    ForceMapper force;
    KpScheduler kp;
    PreContact pre;
    double sink = 0.0;
};


}  // namespace teleop::control::testdata
