// What the operator feels, measured where the operator feels it (issue 11 §1): per squeeze, the
// stiffness K_m = dF/dz of the force the Falcon applies to the hand against the grip's measured
// displacement, by least squares over the loading part, and the force at a fixed displacement past
// the first felt touch (the terminal-force cue people use to compare stiffness: Tan et al. 1995).
// The same fit runs on the world's ground truth (the emulated mechanism) and on the product's own
// view (encoder z, commanded F_m), so the two can be reported side by side.
#pragma once

#include <cmath>
#include <limits>

namespace teleop::world {

struct SqueezeFeel {
    double k_m = 0.0;       // N/m, least-squares slope over the loading part
    double f_at_d = std::numeric_limits<double>::quiet_NaN();  // N at onset + d; NaN if the squeeze stopped short
    double z_onset = 0.0;   // m, grip z where the loading part began
    double f_peak = 0.0;    // N, largest force in the loading part
    int points = 0;
    bool valid = false;     // enough points and a positive spread in z
};

class SqueezeFit {
public:
    static constexpr int kMinPoints = 10;
    // f_min: the loading part starts at this force; d: the displacement of the terminal-force cue.
    explicit SqueezeFit(double f_min = 0.2, double d = 0.010) noexcept : f_min_(f_min), d_(d) {}

    void begin() noexcept { *this = SqueezeFit(f_min_, d_); }
    // One sample of the loading part: grip z (m, positive into the object) and the force (N) that
    // pushes back against it. Samples below f_min before the onset are ignored.
    void add(double z, double f) noexcept;
    SqueezeFeel end() const noexcept;

private:
    double f_min_, d_;
    double sz_ = 0, sf_ = 0, szz_ = 0, szf_ = 0;
    int n_ = 0;
    double z0_ = 0, f_peak_ = 0, f_at_d_ = std::numeric_limits<double>::quiet_NaN();
    double z_prev_ = 0, f_prev_ = 0;
};

}  // namespace teleop::world
