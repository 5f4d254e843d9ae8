// Recursive least squares for the two Hunt-Crossley parameters theta = [k, lambda], exactly the
// recursion of the paper's Eq. (5) (after Diolaiti et al.), plus what the paper leaves out: the
// running weighted residual cost (for the confidence and the exponent bank) and a guard against
// covariance wind-up when beta < 1 and the regressor stops exciting R.
#pragma once

#include <Eigen/Dense>

namespace teleop::control {

class Rls2 {
public:
    enum class Result { updated, updated_windup_limited, rejected_non_finite };

    void reset(const Eigen::Vector2d& theta0, double p0) noexcept;

    // One step of Eq. (5) with regressor mu = [x^n, x^n*x_dot] and measurement phi = F.
    Result update(const Eigen::Vector2d& mu, double phi, double beta, double trace_max) noexcept;

    const Eigen::Vector2d& theta() const noexcept { return theta_; }
    const Eigen::Matrix2d& covariance() const noexcept { return r_; }  // R(t); cov = sigma^2 * R
    double cost() const noexcept { return cost_; }          // sum of beta-weighted e * e_posterior
    // The residual part of cost(): cost() is the regularised LS cost, which includes the prior
    // term beta^t * |theta - theta0|^2 / p0. Comparing filters (the exponent bank) on cost()
    // would favour whichever keeps theta nearest theta(0) = [1, 1]: that biased n by -0.24 on
    // the toy egg (k = 6.8) before this was taken out.
    double data_cost() const noexcept;
    double weight() const noexcept { return weight_; }      // sum of beta^i (= updates when beta = 1)
    int updates() const noexcept { return updates_; }

private:
    Eigen::Vector2d theta_ = Eigen::Vector2d::Ones();
    Eigen::Matrix2d r_ = Eigen::Matrix2d::Identity();
    double cost_ = 0.0;
    double weight_ = 0.0;
    Eigen::Vector2d theta0_ = Eigen::Vector2d::Ones();
    double p0_ = 1.0;
    double prior_weight_ = 1.0;  // beta^t
    int updates_ = 0;
};

}  // namespace teleop::control
