// The profile bank (HcEstimator, exponent_mode = estimated) against a reference double-stage
// estimator (Diolaiti et al. 2005, tests/control/two_stage_ref.hpp) on the same generated
// pre-contacts, same noise, same 10 ms step means, x from the true contact angle. Printed figures
// go to docs/estimator.md; asserted: the bank's secant stiffness and n are the better ones.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "control/contact.hpp"
#include "control/hc_estimator.hpp"
#include "tests/control/precontact_run.hpp"
#include "tests/control/two_stage_ref.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop::control;
using namespace teleop::control::testdata;

namespace {

constexpr int kRuns = 100;
constexpr double kTau = 0.08;

double secant(double k, double n) { return kTau / std::pow(kTau / k, 1.0 / n); }

double p95(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(0.95 * static_cast<double>(v.size() - 1))];
}

struct Errors {
    std::vector<double> k, sec, n;
};

void compare(const HuntCrossley& o, double n0, double& bank_sec_p95, double& ref_sec_p95, double& bank_n,
             double& ref_n) {
    EstimatorConfig cfg;
    cfg.exponent_mode = ExponentMode::estimated;
    cfg.onset_mode = OnsetMode::given;
    cfg.measure = StiffnessMeasure::secant_at_torque;
    HcEstimator bank(cfg);
    ContactDetector det{ContactConfig{}};
    Errors eb, er;
    const double s_true = secant(o.k, o.n);
    for (int r = 0; r < kRuns; ++r) {
        PreContactRun run(o, 7000u + static_cast<unsigned>(r));
        bank.reset();
        det.reset();
        TwoStage ref(n0);
        double sx = 0, sxd = 0, sf = 0;
        int m = 0, ticks = 0;
        bool touched = false;
        // the reference gets the same samples the bank uses: from the true touch (the bank gets
        // them by its history replay), loading and hold, 10-tick means
        for (int i = 0; i < run.ticks(); ++i) {
            const auto s = run.sample(i);
            if (det.update(s.torque, s.angle) == ContactDetector::Edge::touched && !touched) {
                bank.begin_contact(run.contact_angle());
                touched = true;
            }
            bank.tick(s.angle, s.torque);
            const double x = s.angle - run.contact_angle();
            if (x < cfg.x_min || s.x_dot < -cfg.unload_velocity) continue;
            sx += x;
            sxd += s.x_dot;
            sf += s.torque;
            ++m;
            if (++ticks % 10 == 0 && m > 0) {
                ref.update(sx / m, sxd / m, sf / m);
                sx = sxd = sf = 0;
                m = 0;
            }
        }
        const HcEstimate e = bank.estimate();
        eb.sec.push_back(std::fabs(e.k_secant - s_true) / s_true);
        eb.n.push_back(std::fabs(e.n - o.n));
        er.sec.push_back(std::fabs(secant(std::max(ref.k(), 1e-9), ref.n()) - s_true) / s_true);
        er.n.push_back(std::fabs(ref.n() - o.n));
        eb.k.push_back(std::fabs(e.k - o.k) / o.k);
        er.k.push_back(std::fabs(ref.k() - o.k) / o.k);
    }
    auto mean = [](const std::vector<double>& v) {
        double s = 0;
        for (double x : v) s += x;
        return s / static_cast<double>(v.size());
    };
    bank_sec_p95 = p95(eb.sec);
    ref_sec_p95 = p95(er.sec);
    bank_n = mean(eb.n);
    ref_n = mean(er.n);
    std::printf("two_stage: object=%-15s n0=%.1f bank: k_p95=%.3f secant_mean=%.4f secant_p95=%.4f n_abs=%.3f | "
                "two-stage: k_p95=%.3f secant_mean=%.4f secant_p95=%.4f n_abs=%.3f\n",
                o.label.c_str(), n0, p95(eb.k), mean(eb.sec), bank_sec_p95, bank_n, p95(er.k), mean(er.sec), ref_sec_p95,
                ref_n);
}

void bank_beats_two_stage(void**) {
    for (const HuntCrossley& o : {kSoftN2, kHardN11, kDoll, kToyEgg}) {
        for (double n0 : {1.0, 1.5, 2.0}) {
            double bs, rs, bn, rn;
            compare(o, n0, bs, rs, bn, rn);
            assert_true(bs < 0.05);
            assert_true(bs <= rs);
            assert_true(bn <= rn);
        }
    }
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(bank_beats_two_stage)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
