// A reference implementation of the double-stage Hunt-Crossley identification described by
// Diolaiti, Melchiorri and Stramigioli (IEEE T-RO 2005), written from its description (stage A:
// RLS on [k, lambda] with the current n; stage B: scalar RLS on n from ln F - ln(k + lambda*x_dot)
// = n ln x), only to compare against the estimator's profile bank (test_ctl_two_stage,
// docs/estimator.md). Fed the same 10 ms step means as the bank.
#pragma once

#include <cmath>

#include "control/rls.hpp"

namespace teleop::control::testdata {

class TwoStage {
public:
    explicit TwoStage(double n0, double p0 = 1e6, double pn0 = 10.0) : n_(n0), pn_(pn0) {
        a_.reset(Eigen::Vector2d(1.0, 1.0), p0);  // theta(0) = [1, 1] as the paper
    }
    void update(double x, double x_dot, double force) {
        if (!(x > 0.0)) return;
        const double xn = std::pow(x, n_);
        a_.update(Eigen::Vector2d(xn, xn * x_dot), force, 1.0, 1e8);  // stage A
        const double kl = a_.theta()(0) + a_.theta()(1) * x_dot;
        if (!(force > 0.0) || !(kl > 0.0)) {
            ++skipped_;
            return;
        }
        const double y = std::log(force) - std::log(kl), r = std::log(x);  // stage B
        const double g = pn_ * r / (1.0 + r * pn_ * r);
        n_ += g * (y - r * n_);
        pn_ -= g * r * pn_;
        if (n_ < 0.3) n_ = 0.3;
        if (n_ > 4.0) n_ = 4.0;
    }
    double k() const { return a_.theta()(0); }
    double n() const { return n_; }
    long skipped() const { return skipped_; }

private:
    Rls2 a_;
    double n_, pn_;
    long skipped_ = 0;
};

}  // namespace teleop::control::testdata
