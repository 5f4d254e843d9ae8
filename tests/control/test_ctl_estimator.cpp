// Hunt-Crossley estimator on generated pre-contacts: many seeded runs per case, mean and p95 of
// the relative error printed (docs/estimator.md quotes these lines), then asserted.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "control/contact.hpp"
#include "control/hc_estimator.hpp"
#include "tests/control/precontact_run.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop::control;
using namespace teleop::control::testdata;

namespace {

constexpr int kRuns = 100;

struct Stats {
    double k_mean = 0, k_p95 = 0, ks_mean = 0, ks_p95 = 0, n_mean_abs = 0;
    double k_cover = 0, ks_cover = 0;  // fraction with |error| < 1.96 * reported rel std
    int converged = 0;
};

double secant_truth(const HuntCrossley& o, double tau) { return tau / std::pow(tau / o.k, 1.0 / o.n); }

double p95(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(0.95 * static_cast<double>(v.size() - 1))];
}

double mean(const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
}

// One pre-contact fed tick by tick: the contact detector gives the touch; x is measured from the
// true contact angle unless detector_angle (then from the detector's, the paper's way).
HcEstimate run_once(HcEstimator& est, ContactDetector& det, PreContactRun& run, bool detector_angle) {
    est.reset();
    det.reset();
    for (int i = 0; i < run.ticks(); ++i) {
        const auto s = run.sample(i);
        const auto edge = det.update(s.torque, s.angle);
        if (edge == ContactDetector::Edge::touched)
            est.begin_contact(detector_angle ? det.contact_angle() : run.contact_angle());
        if (edge == ContactDetector::Edge::released) est.end_contact();
        est.tick(s.angle, s.torque);
    }
    return est.estimate();
}

Stats run_case(const char* label, const HuntCrossley& o, const EstimatorConfig& cfg, bool detector_angle = false) {
    assert_true(validate(cfg).empty());
    HcEstimator est(cfg);
    ContactDetector det{ContactConfig{}};
    std::vector<double> ek, es;
    Stats st;
    const double ks_true = secant_truth(o, cfg.secant_torque);
    int kc = 0, sc = 0;
    for (int r = 0; r < kRuns; ++r) {
        PreContactRun run(o, 7000u + static_cast<unsigned>(r));
        const HcEstimate e = run_once(est, det, run, detector_angle);
        const double rk = std::fabs(e.k - o.k) / o.k, rs = std::fabs(e.k_secant - ks_true) / ks_true;
        ek.push_back(rk);
        es.push_back(rs);
        kc += rk < 1.96 * e.k_rel_std;
        sc += rs < 1.96 * e.k_secant_rel_std;
        st.converged += e.converged;
        st.n_mean_abs += std::fabs(e.n - o.n) / kRuns;
    }
    st.k_mean = mean(ek);
    st.k_p95 = p95(ek);
    st.ks_mean = mean(es);
    st.ks_p95 = p95(es);
    st.k_cover = static_cast<double>(kc) / kRuns;
    st.ks_cover = static_cast<double>(sc) / kRuns;
    std::printf("estimator: case=%-22s object=%-15s runs=%d k_err_mean=%.4f k_err_p95=%.4f "
                "secant_err_mean=%.4f secant_err_p95=%.4f n_abs_err=%.3f converged=%d/%d "
                "cover_k=%.2f cover_secant=%.2f\n",
                label, o.label.c_str(), kRuns, st.k_mean, st.k_p95, st.ks_mean, st.ks_p95, st.n_mean_abs,
                st.converged, kRuns, st.k_cover, st.ks_cover);
    return st;
}

EstimatorConfig fixed_n(double n, int period, bool average) {
    EstimatorConfig c;
    c.exponent_mode = ExponentMode::fixed;
    c.assumed_n = n;
    c.update_period_ticks = period;
    c.average_within_step = average;
    c.measure = StiffnessMeasure::hc_k;
    c.onset_mode = OnsetMode::given;  // x from the true contact angle: the estimator's own accuracy
    c.converged_rel_std = 0.025;      // +-5 % at 95 %
    return c;
}

EstimatorConfig estimated_n() {
    EstimatorConfig c;
    c.exponent_mode = ExponentMode::estimated;
    c.onset_mode = OnsetMode::given;
    c.converged_rel_std = 0.025;
    c.measure = StiffnessMeasure::secant_at_torque;
    return c;
}

const HuntCrossley kEmu[] = {kDoll, kOceanBall, kTennisBall, kToyEgg, kWaterBottle};
const HuntCrossley kVaried[] = {kSoftN2, kSoftN17, kHardN12, kHardN11};

// The paper read literally: one sample per 10 ms step. At sigma = 0.02 N*m on a 0.1 N*m
// pre-contact it does not reach 5 % at p95 for any object: this is the figure that proves it.
void paper_step_misses_5_percent(void**) {
    for (const HuntCrossley& o : kEmu) {
        const Stats s = run_case("paper_10ms_one_sample", o, fixed_n(1.5, 10, false));
        assert_true(s.k_p95 > 0.05);
        assert_true(s.converged < 50);  // and the confidence says so
    }
}

// The default step: the paper's 10 ms, Eq. (5) fed the mean of the step's ten samples.
void default_10ms_averaged_reaches_5_percent(void**) {
    const EstimatorConfig def;
    assert_true(def.update_period_ticks == 10 && def.average_within_step);
    for (const HuntCrossley& o : kEmu) {
        const Stats s = run_case("10ms_averaged", o, fixed_n(1.5, 10, true));
        assert_true(s.k_p95 < 0.05);
        assert_true(s.k_mean < 0.025);
        assert_true(s.converged >= 90);
    }
}

// The other fix: Eq. (5) on every 1 kHz sample.
void every_sample_reaches_5_percent(void**) {
    for (const HuntCrossley& o : {kDoll, kToyEgg}) {
        const Stats s = run_case("1ms_every_sample", o, fixed_n(1.5, 1, true));
        assert_true(s.k_p95 < 0.05);
    }
}

// A wrong assumed n ruins k however good the filter: the error is bias, not noise, and the
// covariance does not see it.
void wrong_assumed_n_biases_k(void**) {
    for (const HuntCrossley& o : {kDoll, kToyEgg}) {
        const Stats s = run_case("assumed_n=1.2", o, fixed_n(1.2, 10, true));
        assert_true(s.k_mean > 0.2);
        assert_true(s.k_cover < 0.1);
    }
    for (const HuntCrossley& o : {kSoftN2, kHardN11}) {
        const Stats s = run_case("assumed_n=1.5", o, fixed_n(1.5, 10, true));
        assert_true(s.k_mean > 0.2);
        assert_true(s.k_cover < 0.1);
    }
}

// n estimated: the secant stiffness is within 5 % at p95 for every object, whatever its n; the
// raw k (its value at x = 1 rad, far outside the data) is not, and its reported standard deviation
// says so honestly (coverage near 95 %).
void estimated_n_secant_within_5_percent(void**) {
    for (const HuntCrossley& o : kVaried) {
        const Stats s = run_case("estimated_n", o, estimated_n());
        assert_true(s.ks_p95 < 0.05);
        assert_true(s.ks_mean < 0.02);
        assert_true(s.n_mean_abs < 0.25);
        assert_true(s.converged >= 85);
        assert_true(s.ks_cover >= 0.85);
        assert_true(s.k_cover >= 0.85);
    }
    for (const HuntCrossley& o : {kDoll, kToyEgg}) {
        const Stats s = run_case("estimated_n", o, estimated_n());
        assert_true(s.ks_p95 < 0.05);
        assert_true(s.k_p95 > 0.05);  // k itself is not identifiable to 5 % with n free
    }
}

// Confidence: the reported 1-sigma covers the truth about 95 % of the time at 1.96 sigma, so
// `converged` (sigma <= 2.5 %) means "within about 5 %".
void confidence_is_calibrated(void**) {
    for (const HuntCrossley& o : {kOceanBall, kTennisBall}) {
        const Stats s = run_case("calibration", o, fixed_n(1.5, 10, true));
        assert_true(s.k_cover >= 0.88 && s.k_cover <= 1.0);
    }
}

// The contact angle from the strain-gauge threshold (the paper's "distance moved after it
// initially contacts") lies past the true touch at this noise. Taken as given, it biases k by
// about +100 % and the confidence cannot see it (bias, not noise). The default onset bank finds
// the touch from the same data: no bias, and a confidence that knows the price (the touch angle
// of a 2 N squeeze is itself uncertain, so the spread grows from ~2 % to ~10 % at p95).
void detector_contact_angle(void**) {
    EstimatorConfig given;
    given.onset_mode = OnsetMode::given;
    for (const HuntCrossley& o : {kDoll, kToyEgg}) {
        const Stats s = run_case("detector_angle_given", o, given, true);
        assert_true(s.k_mean > 0.5);
        assert_true(s.k_cover < 0.1);
    }
    for (const HuntCrossley& o : kEmu) {
        const Stats s = run_case("detector_angle_onset_bank", o, EstimatorConfig{}, true);
        assert_true(s.k_mean < 0.05);
        assert_true(s.k_p95 < 0.12);
        assert_true(s.k_cover >= 0.85);
        assert_true(s.converged >= 70);
    }
}

// ---- guards ----------------------------------------------------------------------------------

void no_contact_no_update(void**) {
    HcEstimator est{EstimatorConfig{}};
    for (int i = 0; i < 500; ++i) assert_int_equal(static_cast<int>(est.tick(0.5 + 1e-3 * i, 0.05)),
                                                   static_cast<int>(TickStatus::idle));
    assert_int_equal(est.estimate().updates, 0);
    assert_false(est.estimate().converged);
    assert_int_equal(est.counters().updates, 0);
}

void small_x_is_skipped(void**) {
    EstimatorConfig cfg;
    cfg.onset_mode = OnsetMode::given;
    cfg.x_min = 0.01;
    HcEstimator est(cfg);
    est.begin_contact(1.0);
    // creeping inside x_min: every sample skipped, no update
    for (int i = 0; i < 200; ++i) est.tick(1.0 + 0.009 * i / 200.0, 0.01);
    assert_int_equal(est.estimate().updates, 0);
    assert_int_equal(static_cast<int>(est.counters().skipped_small_x), 200);
}

void unloading_is_skipped(void**) {
    HcEstimator est{EstimatorConfig{}};
    // load along tau = 1.32 x^1.5, then unload fast: the unloading ticks are skipped
    est.begin_contact(0.0);
    double angle = 0.0;
    for (int i = 0; i < 300; ++i) {
        angle = 0.2 * i / 300.0;
        est.tick(angle, kOceanBall.k * std::pow(angle, 1.5));
    }
    const int before = est.estimate().updates;
    for (int i = 0; i < 100; ++i) {
        angle -= 0.2 / 100.0;  // -2 rad/s
        est.tick(angle, 0.5 * kOceanBall.k * std::pow(std::max(angle, 0.0), 1.5));
    }
    assert_true(est.counters().skipped_unloading >= 90);
    assert_true(est.estimate().updates <= before + 1);  // at most the step already in progress
}

void bad_input_counted_state_kept(void**) {
    HcEstimator est{EstimatorConfig{}};
    est.begin_contact(0.0);
    for (int i = 1; i <= 400; ++i) {
        const double x = 0.15 * i / 400.0;
        est.tick(x, kOceanBall.k * std::pow(x, 1.5));
    }
    const HcEstimate before = est.estimate();
    assert_int_equal(static_cast<int>(est.tick(NAN, 0.1)), static_cast<int>(TickStatus::bad_input));
    assert_int_equal(static_cast<int>(est.tick(0.1, INFINITY)), static_cast<int>(TickStatus::bad_input));
    est.begin_contact(NAN);
    const HcEstimate after = est.estimate();
    assert_int_equal(static_cast<int>(est.counters().bad_input), 3);
    assert_true(before.k == after.k && before.updates == after.updates);
}

void reset_per_object(void**) {
    HcEstimator est{fixed_n(1.5, 10, true)};
    // A constant-speed squeeze alone makes x^n and x^n*x_dot collinear (k and lambda trade off);
    // the hold that follows (x_dot = 0) separates them, as in every real pre-contact.
    est.begin_contact(0.2);
    for (int i = 1; i <= 700; ++i) {
        const double x = 0.15 * std::min(i, 500) / 500.0;
        est.tick(0.2 + x, kOceanBall.k * std::pow(x, 1.5));
    }
    assert_true(std::fabs(est.estimate().k - kOceanBall.k) < 0.01 * kOceanBall.k);
    est.reset();
    const HcEstimate e = est.estimate();
    assert_int_equal(e.updates, 0);
    assert_true(e.k == 1.0 && e.lambda == 1.0);  // theta(0) = [1, 1] (§2.2)
    // and the next object is estimated from its own contact angle
    est.begin_contact(0.5);
    HcEstimator fresh{fixed_n(1.5, 10, true)};
    fresh.begin_contact(0.5);
    for (int i = 1; i <= 700; ++i) {
        const double x = 0.1 * std::min(i, 500) / 500.0;
        est.tick(0.5 + x, kToyEgg.k * std::pow(x, 1.5));
        fresh.tick(0.5 + x, kToyEgg.k * std::pow(x, 1.5));
    }
    // nothing of the first object survives the reset: identical to a new estimator
    assert_true(est.estimate().k == fresh.estimate().k);
    assert_true(est.estimate().lambda == fresh.estimate().lambda);
    // the weak prior toward theta(0) = [1, 1] costs about 1 % on this barely excited lambda
    assert_true(std::fabs(est.estimate().k - kToyEgg.k) < 0.03 * kToyEgg.k);
}

// Noise-free Hunt-Crossley data with real damping: the bank recovers k, lambda and n.
void noiseless_recovers_all_three(void**) {
    HcEstimator est{estimated_n()};
    const HuntCrossley o{"test", "test", 1.7, 0.4, 1.63, {}, {}};
    est.begin_contact(0.3);
    for (int i = 1; i <= 800; ++i) {
        const double t = i * 1e-3;
        const double x = 0.1 * (1.0 - std::cos(3.14159265 * t / 0.8)) + 0.05 * t;
        const double xd = 0.1 * 3.14159265 / 0.8 * std::sin(3.14159265 * t / 0.8) + 0.05;
        est.tick(0.3 + x, hc_torque(o, x, xd));
    }
    const HcEstimate e = est.estimate();
    std::printf("estimator: noiseless k=%.4f lambda=%.4f n=%.4f\n", e.k, e.lambda, e.n);
    assert_true(std::fabs(e.n - o.n) < 0.02);
    assert_true(std::fabs(e.k - o.k) < 0.03 * o.k);
    assert_true(std::fabs(e.lambda - o.lambda) < 0.2 * o.lambda);
    assert_true(e.converged);
}

// The onset bank on clean data: hinted 30 mrad late (as the threshold would be), it finds the
// touch and k; the history backlog is fed at most replay_per_tick + 1 samples per tick.
void onset_bank_finds_the_touch(void**) {
    const EstimatorConfig cfg;
    HcEstimator est(cfg);
    const double contact = 0.8;
    auto angle_at = [&](int i) { return contact - 0.15 + 0.25 * std::min(i, 1000) / 1000.0; };  // 0.25 rad/s
    for (int i = 0; i < 900; ++i) {  // 300 ticks loading before the late hint
        const double a = angle_at(i);
        est.tick(a, hc_torque(kTennisBall, a - contact, a < contact ? 0.0 : 0.25));
    }
    est.begin_contact(contact + 0.03);
    std::uint64_t prev = est.counters().replayed;
    for (int i = 900; i < 1400; ++i) {
        const double a = angle_at(i);
        est.tick(a, hc_torque(kTennisBall, a - contact, i < 1000 ? 0.25 : 0.0));
        const std::uint64_t now = est.counters().replayed;
        assert_true(now - prev <= static_cast<std::uint64_t>(cfg.replay_per_tick + 1));
        prev = now;
    }
    // the 500 history samples plus the ~21 that arrived during the catch-up
    assert_true(est.counters().replayed >= 500 && est.counters().replayed <= 530);
    const HcEstimate e = est.estimate();
    std::printf("estimator: onset bank contact_angle=%.5f (truth %.5f) k=%.4f (truth %.4f)\n",
                e.contact_angle, contact, e.k, kTennisBall.k);
    assert_true(std::fabs(e.contact_angle - contact) < 0.001);
    assert_true(std::fabs(e.k - kTennisBall.k) < 0.01 * kTennisBall.k);
    assert_true(e.converged && !e.at_grid_edge);
}

// A contact shorter than the catch-up still gets its backlog fed, up to where it ended.
void short_contact_backlog_is_fed(void**) {
    const EstimatorConfig cfg;
    HcEstimator est(cfg);
    for (int i = 0; i < 600; ++i) est.tick(0.5 + 1e-4 * i, 0.001 * i);
    est.begin_contact(0.52);
    est.tick(0.56, 0.6);
    est.end_contact();
    for (int i = 0; i < 50; ++i) est.tick(0.5, 0.0);
    assert_int_equal(static_cast<int>(est.counters().replayed), cfg.replay_ticks + 1);  // + the touch tick's
    const std::uint64_t fed = est.counters().replayed;
    for (int i = 0; i < 50; ++i) est.tick(0.5, 0.0);  // after the backlog: nothing more is fed
    assert_true(est.counters().replayed == fed);
    assert_true(est.tick(0.5, 0.0) == TickStatus::idle);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(paper_step_misses_5_percent),
        cmocka_unit_test(default_10ms_averaged_reaches_5_percent),
        cmocka_unit_test(every_sample_reaches_5_percent),
        cmocka_unit_test(wrong_assumed_n_biases_k),
        cmocka_unit_test(estimated_n_secant_within_5_percent),
        cmocka_unit_test(confidence_is_calibrated),
        cmocka_unit_test(detector_contact_angle),
        cmocka_unit_test(no_contact_no_update),
        cmocka_unit_test(small_x_is_skipped),
        cmocka_unit_test(unloading_is_skipped),
        cmocka_unit_test(bad_input_counted_state_kept),
        cmocka_unit_test(reset_per_object),
        cmocka_unit_test(noiseless_recovers_all_three),
        cmocka_unit_test(onset_bank_finds_the_touch),
        cmocka_unit_test(short_contact_backlog_is_fed),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
