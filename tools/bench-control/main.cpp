// bench-control: cost of the control core on this machine. Prints `key: value` lines:
//   rls_update_ns            median of one Eq. (5) update (Rls2::update)
//   estimator_tick_ns        one HcEstimator::tick in contact, default config (19-filter onset bank)
//   estimator_tick_paper_ns  the same with the paper's single filter (onset given, n fixed)
//   estimator_catchup_tick_ns the tick right after a first touch: the current sample plus 24 of
//                            the 500-tick history backlog (about 21 such ticks per object)
//   estimate_ns              one HcEstimator::estimate() (bank minimum, refinement, confidence)
//   control_tick_ns          one 1 kHz tick of the REAL control steps teleopd runs: the master's
//                            link loop, the slave's link loop and estimator loop (MasterControl,
//                            SlaveControl, EstimatorLoop with their rings and an in-memory link),
//                            in the lockstep rig while the scripted operator runs Exp. 2 on the
//                            tennis ball (pre-contact, K_s, k_p, squeezes); the world's steps untimed
//   control_tick_paper_ns    the same with the paper's estimator configuration
//   ratio_control_tick_vs_paper
// Each figure is the median over 9 runs of the mean over a batch; data generated beforehand
// (control_tick*: the median over 9 consecutive 2 s windows of virtual time of the mean per tick).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "control/contact.hpp"
#include "control/force_map.hpp"
#include "control/hc_estimator.hpp"
#include "control/kp.hpp"
#include "control/motion_map.hpp"
#include "control/precontact.hpp"
#include "control/stiffness.hpp"
#include "tests/control/precontact_run.hpp"
#include "tests/system/control_steps.hpp"
#include "rt/version.hpp"

using namespace teleop::control;
using Clock = std::chrono::steady_clock;

namespace {

volatile double g_sink = 0.0;

template <class F>
double median_ns(int batch, F&& body) {
    std::vector<double> runs;
    for (int r = 0; r < 9; ++r) {
        const auto t0 = Clock::now();
        for (int i = 0; i < batch; ++i) body(i);
        const auto t1 = Clock::now();
        runs.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / batch);
    }
    std::sort(runs.begin(), runs.end());
    return runs[runs.size() / 2];
}

struct Recorded {
    std::vector<testdata::PreContactRun::Sample> s;
};

Recorded record(const testdata::HuntCrossley& o, unsigned seed) {
    testdata::PreContactRun run(o, seed);
    Recorded r;
    for (int i = 0; i < run.ticks(); ++i) r.s.push_back(run.sample(i));
    return r;
}

// The real steps' mean cost per tick in each of 9 windows of 2 s from 1 s on, the median of them.
double control_tick(const EstimatorConfig& est) {
    sys_test::ControlSteps rig;
    teleop::world::RigSpec spec;
    spec.objects = R"(["tennis-ball"])";
    spec.trials = 3;
    spec.edit_slave = [est](teleop::config::TeleopConfig& c) { c.control.estimator = est; };
    std::string error;
    if (!rig.build(spec, &error)) {
        std::fprintf(stderr, "bench-control: the lockstep rig: %s\n", error.c_str());
        std::exit(1);
    }
    rig.run_for(teleop::rt::kSecond);
    std::vector<double> runs;
    for (int r = 0; r < 9; ++r) {
        const double ns0 = rig.total_ns();
        const std::uint64_t t0 = rig.ticks();
        rig.run_for(2 * teleop::rt::kSecond);
        runs.push_back((rig.total_ns() - ns0) / static_cast<double>(rig.ticks() - t0));
    }
    std::sort(runs.begin(), runs.end());
    return runs[runs.size() / 2];
}

double estimator_tick(const EstimatorConfig& c, const Recorded& rec) {
    // in contact for the whole batch: the loading, hold and release of one pre-contact, repeated
    HcEstimator est(c);
    est.begin_contact(rec.s[150].angle);
    const int len = static_cast<int>(rec.s.size());
    return median_ns(20000, [&](int i) {
        const auto& s = rec.s[static_cast<std::size_t>(150 + i % (len - 150))];
        g_sink = g_sink + static_cast<double>(est.tick(s.angle, s.torque));
    });
}

}  // namespace

int main(int argc, char** argv) {
    if (teleop::answered_help_or_version(argc, argv, "bench-control", "usage: bench-control\n  the estimator and control steps' cost and a lockstep Exp. 2 trial, as key: value lines\n")) return 0;
    const auto tennis = record(testdata::kTennisBall, 1);

    // Eq. (5) alone
    std::vector<Eigen::Vector2d> mu;
    std::vector<double> phi;
    for (int i = 0; i < 1024; ++i) {
        const double x = 0.001 + 0.1 * i / 1024.0;
        mu.emplace_back(std::pow(x, 1.5), std::pow(x, 1.5) * 0.3);
        phi.push_back(5.2 * mu.back()(0));
    }
    Rls2 rls;
    rls.reset(Eigen::Vector2d(1.0, 1.0), 1e6);
    const double rls_ns = median_ns(200000, [&](int i) {
        const auto u = static_cast<std::size_t>(i & 1023);
        g_sink = g_sink + static_cast<double>(rls.update(mu[u], phi[u], 1.0, 1e8));
    });

    EstimatorConfig paper_est;
    paper_est.onset_mode = OnsetMode::given;
    const double est_ns = estimator_tick(EstimatorConfig{}, tennis);
    const double est_paper_ns = estimator_tick(paper_est, tennis);

    // the first ticks after a touch carry the replay backlog
    HcEstimator rep{EstimatorConfig{}};
    std::vector<double> reps;
    for (int r = 0; r < 9; ++r) {
        rep.reset();
        for (std::size_t i = 0; i < 600; ++i) rep.tick(tennis.s[i].angle, tennis.s[i].torque);
        rep.begin_contact(tennis.s[150].angle);
        const auto t0 = Clock::now();
        rep.tick(tennis.s[600].angle, tennis.s[600].torque);
        const auto t1 = Clock::now();
        reps.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    }
    std::sort(reps.begin(), reps.end());

    HcEstimator full{EstimatorConfig{}};
    full.begin_contact(tennis.s[150].angle);
    for (std::size_t i = 150; i < tennis.s.size(); ++i) full.tick(tennis.s[i].angle, tennis.s[i].torque);
    const double estimate_ns = median_ns(20000, [&](int) { g_sink = g_sink + full.estimate().k; });

    const double tick_ns = control_tick(EstimatorConfig{});
    const double tick_paper_ns = control_tick(paper_est);

    std::printf("rls_update_ns: %.1f\n", rls_ns);
    std::printf("estimator_tick_ns: %.1f\n", est_ns);
    std::printf("estimator_tick_paper_ns: %.1f\n", est_paper_ns);
    std::printf("estimator_catchup_tick_ns: %.0f\n", reps[reps.size() / 2]);
    std::printf("estimate_ns: %.1f\n", estimate_ns);
    std::printf("control_tick_ns: %.1f\n", tick_ns);
    std::printf("control_tick_paper_ns: %.1f\n", tick_paper_ns);
    std::printf("ratio_control_tick_vs_paper: %.2f\n", tick_ns / tick_paper_ns);
    return 0;
}
