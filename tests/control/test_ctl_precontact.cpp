// Every transition and every abort of the pre-contact machine, and one whole pre-contact from
// generated strain-gauge data through estimator, Eq. (6) and Eq. (14) to k_p.
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "control/contact.hpp"
#include "control/hc_estimator.hpp"
#include "control/kp.hpp"
#include "control/precontact.hpp"
#include "tests/control/hc_data.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop::control;
using S = PreContactState;
using A = PreContactAbort;

namespace {

// The tick counts below are written for a 50 ms contact-lost grace (the default is 150 ms).
PreContact machine() {
    PreContactConfig pc;
    pc.contact_lost_grace_s = 0.05;
    return PreContact{pc, ForceConfig{}, MappingConfig{}};
}

PreContactInput in(std::array<bool, kFingers> contact = {}, std::array<double, kFingers> force = {},
                   bool valid = false, double ks_paper = 0.0) {
    PreContactInput i;
    i.selected = {true, true, true};
    i.in_contact = contact;
    i.finger_force_n = force;
    i.stiffness.valid = valid;
    i.stiffness.ks_paper = ks_paper;
    return i;
}

void expect(const PreContactOutput& o, S s, A a = A::none) {
    if (o.state != s || o.abort != a)
        fail_msg("state %s (%s), expected %s (%s)", to_string(o.state), to_string(o.abort), to_string(s),
                 to_string(a));
}

// Drive to `release`: all three touch, then one finger keeps touching.
PreContactOutput to_release(PreContact& m) {
    m.start();
    expect(m.tick(in()), S::approach);
    PreContactOutput o = m.tick(in({true, true, true}, {1.0, 1.0, 1.0}));
    expect(o, S::contact);
    for (int i = 1; i < 1000; ++i) o = m.tick(in({true, false, false}, {1.8, 0, 0}));
    expect(o, S::release);
    return o;
}

void happy_path(void**) {
    PreContact m = machine();
    PreContactOutput o = m.tick(in());
    expect(o, S::idle);
    assert_true(o.force_cap_n == 7.0 && !o.estimating && !o.kp_changed);
    m.start();
    o = m.tick(in());
    expect(o, S::approach);
    assert_true(o.force_cap_n == 2.0 && !o.estimating);
    o = m.tick(in({false, true, false}, {0.5, 0.5, 0}));
    expect(o, S::approach);  // the first finger waits for the others (§3.3): the hold has not begun
    assert_true(o.force_cap_n == 2.0 && !o.estimating);
    o = m.tick(in({true, true, true}, {0.5, 0.5, 0.4}));
    expect(o, S::contact);
    // the cap ramps from 0.5 N to 2 N over the first 0.8 s of the hold, then stands at 2 N
    assert_true(o.estimating && std::fabs(o.force_cap_n - (0.5 + 1.5 / 800.0)) < 1e-12);
    double last_cap = o.force_cap_n;
    for (int i = 1; i < 999; ++i) {
        o = m.tick(in({true, true, true}, {1.9, 1.9, 1.9}));
        expect(o, S::contact);
        assert_true(o.force_cap_n >= last_cap && o.force_cap_n <= 2.0);
        last_cap = o.force_cap_n;
        if (i == 399) assert_true(std::fabs(o.force_cap_n - 1.25) < 1e-12);
    }
    assert_true(last_cap == 2.0);
    o = m.tick(in({true, true, true}, {2.0, 2.0, 2.0}));  // hold of 1 s complete
    expect(o, S::release);
    assert_true(o.estimating);
    for (int i = 0; i < 50; ++i) expect(m.tick(in()), S::release);  // within the grace
    o = m.tick(in());
    expect(o, S::estimate_ready);
    assert_false(o.estimating);
    o = m.tick(in({}, {}, true, 700.0));
    expect(o, S::kp_set);
    assert_true(o.kp_changed && std::fabs(o.kp_target - 850.0 * kRadPerDeg) < 1e-12);
    assert_true(o.ks_paper == 700.0 && o.force_cap_n == 7.0);
    o = m.tick(in());
    expect(o, S::kp_set);
    assert_false(o.kp_changed);  // the decision is announced once
}

void abort_no_contact(void**) {
    PreContact m = machine();
    m.start();
    for (int i = 1; i < 10000; ++i) expect(m.tick(in()), S::approach);
    const PreContactOutput o = m.tick(in());
    expect(o, S::aborted, A::no_contact_timeout);
    assert_true(o.kp_changed && std::fabs(o.kp_target - 400.0 * kRadPerDeg) < 1e-12);
    assert_true(o.force_cap_n == 7.0);
}

void abort_force_over_cap_in_each_phase(void**) {
    {
        PreContact m = machine();
        m.start();
        expect(m.tick(in({}, {0, 3.1, 0})), S::aborted, A::force_over_cap);  // approach
    }
    {
        PreContact m = machine();
        m.start();
        m.tick(in({true, true, true}, {1, 1, 1}));
        expect(m.tick(in({true, false, false}, {1, 0, 0})), S::contact);
        expect(m.tick(in({true, false, false}, {3.5, 0, 0})), S::aborted, A::force_over_cap);  // contact
    }
    {
        PreContact m = machine();
        to_release(m);
        const PreContactOutput o = m.tick(in({true, false, false}, {NAN, 0, 0}));  // unknown = over
        expect(o, S::aborted, A::force_over_cap);
        assert_true(std::fabs(o.kp_target - 400.0 * kRadPerDeg) < 1e-12);
    }
    {
        // an unselected finger's force is not the pre-contact's business
        PreContact m = machine();
        m.start();
        PreContactInput i = in({}, {0, 0, 5.0});
        i.selected = {true, true, false};
        expect(m.tick(i), S::approach);
    }
}

void abort_contact_lost(void**) {
    PreContact m = machine();
    m.start();
    m.tick(in({true, true, true}, {1, 1, 1}));
    for (int i = 0; i < 300; ++i) m.tick(in({true, false, false}, {1, 0, 0}));
    for (int i = 0; i < 30; ++i) expect(m.tick(in()), S::contact);  // a 30 ms drop-out is forgiven
    m.tick(in({true, false, false}, {1, 0, 0}));
    for (int i = 0; i < 50; ++i) expect(m.tick(in()), S::contact);
    expect(m.tick(in()), S::aborted, A::contact_lost);
}

void abort_not_converged(void**) {
    PreContact m = machine();
    to_release(m);
    for (int i = 0; i <= 50; ++i) m.tick(in());
    const PreContactOutput o = m.tick(in({}, {}, false, 0.0));
    expect(o, S::aborted, A::not_converged);
    assert_true(o.kp_changed && std::fabs(o.kp_target - 400.0 * kRadPerDeg) < 1e-12);
}

void abort_release_timeout(void**) {
    PreContact m = machine();
    to_release(m);
    for (int i = 1; i < 4999; ++i) expect(m.tick(in({true, false, false}, {1, 0, 0})), S::release);
    expect(m.tick(in({true, false, false}, {1, 0, 0})), S::aborted, A::release_timeout);
}

void cancel_and_restart(void**) {
    PreContact m = machine();
    m.cancel();  // nothing to cancel
    expect(m.tick(in()), S::idle);
    m.start();
    m.tick(in());
    m.cancel();
    const PreContactOutput o = m.tick(in());
    expect(o, S::aborted, A::cancelled);
    assert_true(std::string(to_string(o.abort)).size() > 3);
    m.start();  // a fresh pre-contact after an abort
    expect(m.tick(in()), S::approach);
    expect(m.tick(in({true, true, true}, {1, 1, 1})), S::contact);
}

// One whole pre-contact: three fingers on the tennis ball, the 2 N squeeze of ~1 s generated with
// the strain-gauge noise, contact detection, estimators with the default configuration (contact
// angle hinted by the detector, refined by the onset bank), Eq. (6), Eq. (14), ramped k_p.
void whole_precontact(void**) {
    using namespace teleop::control::testdata;
    // The generated runs press for a fixed 0.8-1.2 s each, not waiting for the machine to say
    // "release" as the operator does; the hold counts from the last finger's touch, so a shorter
    // hold keeps it inside every finger's contact.
    ControlConfig cfg;
    cfg.precontact.hold_s = 0.6;
    PreContact m{cfg.precontact, cfg.force, cfg.mapping};
    KpScheduler kp{cfg.mapping, 1000.0};
    std::array<HcEstimator, kFingers> est{HcEstimator{cfg.estimator}, HcEstimator{cfg.estimator},
                                          HcEstimator{cfg.estimator}};
    std::array<ContactDetector, kFingers> det{ContactDetector{cfg.contact}, ContactDetector{cfg.contact},
                                              ContactDetector{cfg.contact}};
    std::array<PreContactRun, kFingers> runs{PreContactRun{kTennisBall, 1}, PreContactRun{kTennisBall, 2},
                                             PreContactRun{kTennisBall, 3}};
    for (auto& e : est) e.reset();
    m.start();
    std::array<bool, kFingers> touched{};
    PreContactOutput o;
    const int total = std::max({runs[0].ticks(), runs[1].ticks(), runs[2].ticks()}) + 200;
    for (int t = 0; t < total; ++t) {
        PreContactInput pi;
        pi.selected = {true, true, true};
        std::array<HcEstimate, kFingers> e;
        for (std::size_t f = 0; f < 3; ++f) {
            const int i = std::min(t, runs[f].ticks() - 1);
            auto s = runs[f].sample(i);
            if (t >= runs[f].ticks()) s.torque = 0.0;
            const auto edge = det[f].update(s.torque, s.angle);
            if (edge == ContactDetector::Edge::touched) {
                est[f].begin_contact(det[f].contact_angle());
                touched[f] = true;
            }
            if (edge == ContactDetector::Edge::released) est[f].end_contact();
            if (o.estimating || m.state() == S::approach) est[f].tick(s.angle, s.torque);
            pi.in_contact[f] = det[f].in_contact();
            pi.finger_force_n[f] = det[f].filtered_torque() / kLeverM;
            e[f] = est[f].estimate();
        }
        pi.stiffness = aggregate_stiffness(e, touched, cfg.mapping);
        o = m.tick(pi);
        if (o.kp_changed) kp.request(o.kp_target);
        kp.tick(pi.in_contact[0] || pi.in_contact[1] || pi.in_contact[2]);
        if (o.state == S::kp_set || o.state == S::aborted) break;
    }
    expect(o, S::kp_set);
    const double ks_paper_true = cfg.mapping.ks_to_paper(kTennisBall.k);
    std::printf("precontact: tennis ball K_s paper-scale %.1f (truth %.1f), k_p target %.1f deg/m\n",
                o.ks_paper, ks_paper_true, o.kp_target / kRadPerDeg);
    // three fingers at ~4.5 % 1-sigma each (docs/estimator.md): the mean within 10 %
    assert_true(std::fabs(o.ks_paper - ks_paper_true) < 0.10 * ks_paper_true);
    for (int i = 0; i < 600; ++i) kp.tick(false);
    assert_true(std::fabs(kp.current() - o.kp_target) < 1e-12);
}

// Eq. (6) over three fingers, 100 seeded pre-contacts per object, default configuration and the
// detector's contact angle: the object's K_s, which is what sets k_p.
void object_stiffness_over_seeded_runs(void**) {
    using namespace teleop::control::testdata;
    const ControlConfig cfg;
    for (const HcObject& o : {kDoll, kOceanBall, kTennisBall, kToyEgg}) {
        std::vector<double> err;
        for (int r = 0; r < 100; ++r) {
            std::array<HcEstimator, kFingers> est{HcEstimator{cfg.estimator}, HcEstimator{cfg.estimator},
                                                  HcEstimator{cfg.estimator}};
            std::array<HcEstimate, kFingers> e;
            std::array<bool, kFingers> touched{};
            for (std::size_t f = 0; f < 3; ++f) {
                ContactDetector det{cfg.contact};
                PreContactRun run(o, 9000u + 3u * static_cast<unsigned>(r) + static_cast<unsigned>(f));
                for (int i = 0; i < run.ticks(); ++i) {
                    const auto smp = run.sample(i);
                    const auto edge = det.update(smp.torque, smp.angle);
                    if (edge == ContactDetector::Edge::touched) {
                        est[f].begin_contact(det.contact_angle());
                        touched[f] = true;
                    }
                    if (edge == ContactDetector::Edge::released) est[f].end_contact();
                    est[f].tick(smp.angle, smp.torque);
                }
                for (int i = 0; i < 100; ++i) est[f].tick(0.0, 0.0);  // the release's 50 ms grace and more
                e[f] = est[f].estimate();
            }
            const ObjectStiffness ks = aggregate_stiffness(e, touched, cfg.mapping);
            if (ks.valid) err.push_back(std::fabs(ks.ks_si - o.k) / o.k);
        }
        std::sort(err.begin(), err.end());
        double mean = 0.0;
        for (double v : err) mean += v / static_cast<double>(err.size());
        const double p95 = err[static_cast<std::size_t>(0.95 * static_cast<double>(err.size() - 1))];
        std::printf("precontact: object=%-15s K_s (Eq. 6, 3 fingers) valid=%zu/100 err_mean=%.4f err_p95=%.4f\n",
                    o.name, err.size(), mean, p95);
        assert_true(err.size() >= 95);
        assert_true(mean < 0.03);
        assert_true(p95 < 0.06);
    }
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(happy_path),
        cmocka_unit_test(abort_no_contact),
        cmocka_unit_test(abort_force_over_cap_in_each_phase),
        cmocka_unit_test(abort_contact_lost),
        cmocka_unit_test(abort_not_converged),
        cmocka_unit_test(abort_release_timeout),
        cmocka_unit_test(cancel_and_restart),
        cmocka_unit_test(whole_precontact),
        cmocka_unit_test(object_stiffness_over_seeded_runs),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
