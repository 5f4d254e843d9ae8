// Eq. (5) recursion, its guards, and the velocity estimate.
#include <cmath>
#include <cstdio>
#include <random>

#include "control/config.hpp"
#include "control/rls.hpp"
#include "control/velocity.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop::control;

namespace {

// With beta = 1 Eq. (5) is exactly the regularised batch least squares:
// theta = (R0^-1 + sum mu mu')^-1 (R0^-1 theta0 + sum mu phi).
void matches_batch_least_squares(void**) {
    Rls2 rls;
    const Eigen::Vector2d theta0(1.0, 1.0);
    rls.reset(theta0, 100.0);
    Eigen::Matrix2d a = Eigen::Matrix2d::Identity() / 100.0;
    Eigen::Vector2d b = a * theta0;
    std::mt19937_64 rng(3);
    std::normal_distribution<double> noise(0.0, 0.01);
    double cost_direct_check = 0.0;
    for (int i = 0; i < 200; ++i) {
        const double x = 0.01 * (i + 1), xd = std::sin(0.05 * i);
        const Eigen::Vector2d mu(std::pow(x, 1.4), std::pow(x, 1.4) * xd);
        const double phi = mu.dot(Eigen::Vector2d(2.0, 0.3)) + noise(rng);
        assert_int_equal(static_cast<int>(rls.update(mu, phi, 1.0, 1e9)), static_cast<int>(Rls2::Result::updated));
        a += mu * mu.transpose();
        b += mu * phi;
        cost_direct_check += phi * phi;
    }
    const Eigen::Vector2d batch = a.ldlt().solve(b);
    assert_true((rls.theta() - batch).norm() < 1e-9 * batch.norm());
    assert_true((rls.covariance() - a.inverse()).norm() < 1e-9 * a.inverse().norm());
    // the cost recursion equals the batch residual sum of squares (plus the tiny prior term)
    double rss = 0.0;
    rng.seed(3);
    std::normal_distribution<double> noise2(0.0, 0.01);
    for (int i = 0; i < 200; ++i) {
        const double x = 0.01 * (i + 1), xd = std::sin(0.05 * i);
        const Eigen::Vector2d mu(std::pow(x, 1.4), std::pow(x, 1.4) * xd);
        const double phi = mu.dot(Eigen::Vector2d(2.0, 0.3)) + noise2(rng);
        rss += std::pow(phi - mu.dot(batch), 2);
    }
    const double prior = (batch - theta0).squaredNorm() / 100.0;
    assert_true(std::fabs(rls.cost() - (rss + prior)) < 1e-9 + 1e-6 * rss);
    assert_true(std::fabs(rls.data_cost() - rss) < 1e-9 + 1e-6 * rss);
    assert_int_equal(rls.updates(), 200);
    (void)cost_direct_check;
}

// beta < 1 with a regressor that stops exciting: the covariance would wind up as beta^-t; the
// guard holds trace(R) at the cap and says so.
void windup_is_capped(void**) {
    Rls2 rls;
    rls.reset(Eigen::Vector2d(1.0, 1.0), 1.0);
    int limited = 0;
    for (int i = 0; i < 5000; ++i) {
        const Eigen::Vector2d mu(0.0, 0.0);  // no excitation at all
        if (rls.update(mu, 0.0, 0.98, 1e3) == Rls2::Result::updated_windup_limited) ++limited;
        assert_true(rls.covariance().trace() <= 1e3 * 1.0000001);
    }
    assert_true(limited > 4000);
    // and the first informative sample after it moves theta toward the data with a bounded gain
    // (uncapped, R would be 0.98^-5000 ~ 1e44 and any noise on that sample would be taken whole)
    assert_true(rls.update(Eigen::Vector2d(0.1, 0.0), 0.2, 0.98, 1e3) != Rls2::Result::rejected_non_finite);
    assert_true(rls.theta()(0) > 1.5 && rls.theta()(0) < 2.0);
    assert_true(rls.covariance().allFinite());
    assert_true(rls.theta()(1) == 1.0);  // the direction without data is left alone
}

void non_finite_is_rejected(void**) {
    Rls2 rls;
    rls.reset(Eigen::Vector2d(1.0, 1.0), 10.0);
    rls.update(Eigen::Vector2d(0.5, 0.1), 1.0, 1.0, 1e6);
    const Eigen::Vector2d before = rls.theta();
    assert_int_equal(static_cast<int>(rls.update(Eigen::Vector2d(NAN, 0.1), 1.0, 1.0, 1e6)),
                     static_cast<int>(Rls2::Result::rejected_non_finite));
    assert_int_equal(static_cast<int>(rls.update(Eigen::Vector2d(0.5, 0.1), INFINITY, 1.0, 1e6)),
                     static_cast<int>(Rls2::Result::rejected_non_finite));
    assert_true(rls.theta() == before);
    assert_int_equal(rls.updates(), 1);
}

void slope_exact_on_a_ramp(void**) {
    WindowSlope v(10, 1000.0);
    assert_true(v.slope() == 0.0);
    for (int i = 0; i < 50; ++i) {
        v.push(1.234 + 0.7e-3 * i);  // 0.7 rad/s
        if (i >= 1) assert_true(std::fabs(v.slope() - 0.7) < 1e-9);
    }
    v.reset();
    assert_int_equal(v.count(), 0);
}

void slope_smooths_quantisation(void**) {
    const double lsb = 1.227e-5;  // BH8-280 joint encoder
    WindowSlope v(10, 1000.0);
    double worst = 0.0;
    for (int i = 0; i < 2000; ++i) {
        v.push(std::round(0.05e-3 * i / lsb) * lsb);  // 0.05 rad/s, about 4 counts per tick
        if (i > 10) worst = std::fmax(worst, std::fabs(v.slope() - 0.05));
    }
    std::printf("velocity: worst error at 0.05 rad/s with encoder quantisation: %.4f rad/s\n", worst);
    assert_true(worst < 0.005);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(matches_batch_least_squares), cmocka_unit_test(windup_is_capped),
        cmocka_unit_test(non_finite_is_rejected),      cmocka_unit_test(slope_exact_on_a_ramp),
        cmocka_unit_test(slope_smooths_quantisation),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
