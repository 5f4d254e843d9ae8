#include "control/rls.hpp"

#include <cmath>

namespace teleop::control {

void Rls2::reset(const Eigen::Vector2d& theta0, double p0) noexcept {
    theta_ = theta0;
    r_ = p0 * Eigen::Matrix2d::Identity();
    cost_ = 0.0;
    weight_ = 0.0;
    updates_ = 0;
    theta0_ = theta0;
    p0_ = p0;
    prior_weight_ = 1.0;
}

double Rls2::data_cost() const noexcept {
    const double c = cost_ - prior_weight_ * (theta_ - theta0_).squaredNorm() / p0_;
    return c > 0.0 ? c : 0.0;
}

Rls2::Result Rls2::update(const Eigen::Vector2d& mu, double phi, double beta, double trace_max) noexcept {
    // Eq. (5): Q(t+1) = R(t) mu / (beta + mu' R(t) mu)
    const Eigen::Vector2d rmu = r_ * mu;
    const double denom = beta + mu.dot(rmu);
    const Eigen::Vector2d q = rmu / denom;
    // theta(t+1) = theta(t) + Q (phi - mu' theta(t))
    const double e = phi - mu.dot(theta_);
    const Eigen::Vector2d theta_new = theta_ + q * e;
    // R(t+1) = (I - Q mu') R(t) / beta; symmetrised so rounding cannot make it indefinite.
    Eigen::Matrix2d r_new = r_ - q * rmu.transpose();
    r_new = 0.5 * (r_new + r_new.transpose());
    Result result = Result::updated;
    if (beta < 1.0) {
        // Wind-up guard: forgetting divides R by beta every step; with no excitation R grows
        // without bound and the next informative sample makes theta jump. Forget only while the
        // trace stays under the cap.
        if (r_new.trace() / beta <= trace_max) {
            r_new /= beta;
        } else {
            result = Result::updated_windup_limited;
        }
    }
    // A posteriori error; the LS cost recursion J = beta*J + e*eps (exact for weighted LS).
    const double eps = e * beta / denom;
    if (!(std::isfinite(denom) && denom > 0.0 && theta_new.allFinite() && r_new.allFinite() &&
          r_new(0, 0) > 0.0 && r_new(1, 1) > 0.0 && std::isfinite(e * eps)))
        return Result::rejected_non_finite;
    theta_ = theta_new;
    r_ = r_new;
    cost_ = beta * cost_ + e * eps;
    weight_ = beta * weight_ + 1.0;
    prior_weight_ *= beta;
    ++updates_;
    return result;
}

}  // namespace teleop::control
