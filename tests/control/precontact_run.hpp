// Hunt-Crossley pre-contact data for the control suites and bench-control: a finger approaches,
// loads an object to about 2 N in ~0.6 s, holds, releases; torque with the strain-gauge noise of
// the brief (sigma = 0.02 N*m = half the paper's 0.04 N*m accuracy, 12-bit over +-1 N*m), angle
// quantised to the BH8-280 encoder. Seeded, never time-seeded. The objects come from the object
// files (tests/support/objects_file.hpp): the emulator's tools/deploy/objects.toml and, for
// exponents other than 1.5, tests/control/objects-exponents.toml.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>

#include "control/hand_shape.hpp"
#include "drivers/hand_emu/objects.hpp"
#include "tests/support/objects_file.hpp"

namespace teleop::control::testdata {

using hand_emu::HuntCrossley;

// The emulator's objects (n = 1.5 for all; at the 2 N pre-contact, 0.1 N*m at a 5 cm lever, the
// penetration runs from 0.06 rad on the egg to 0.12 rad on the doll) ...
inline const HuntCrossley& kDoll = test::object("plush-doll");
inline const HuntCrossley& kOceanBall = test::object("ocean-ball");
inline const HuntCrossley& kTennisBall = test::object("tennis-ball");
inline const HuntCrossley& kToyEgg = test::object("toy-egg");
inline const HuntCrossley& kWaterBottle = test::object("water-bottle");
// ... and objects whose exponent is not 1.5, for the wrong-n and estimated-n cases.
inline const hand_emu::ObjectTable kExponentSet = test::load_object_file("tests/control/objects-exponents.toml");
inline const HuntCrossley& kSoftN2 = test::object("soft-n2", kExponentSet);
inline const HuntCrossley& kSoftN17 = test::object("medium-n17", kExponentSet);
inline const HuntCrossley& kHardN12 = test::object("hard-n12", kExponentSet);
inline const HuntCrossley& kHardN11 = test::object("hard-n11", kExponentSet);

inline constexpr double kSigmaTorque = 0.02;            // N*m, 2-sigma = 0.04 N*m accuracy (§3.1)
inline constexpr double kTorqueLsb = 2.0 / 4096.0;      // 12 bits over +-1 N*m
inline constexpr double kEncoderLsb = (140.0 * 3.14159265358979323846 / 180.0) / 199111.0;
inline constexpr double kLeverM = control::kFingerLeverM;  // fingertip force = torque / lever

inline double quantise_torque(double tau) {
    long counts = std::lround(tau / kTorqueLsb) + 2048;
    counts = std::clamp(counts, 0L, 4095L);
    return static_cast<double>(counts - 2048) * kTorqueLsb;
}

inline double hc_torque(const HuntCrossley& o, double x, double x_dot) {
    return hand_emu::contact_torque(o, x, x_dot);  // Eq. (4), clipped at 0
}

// One pre-contact: ticks at 1 kHz, sample(i) gives angle, true torque and measured torque.
class PreContactRun {
public:
    PreContactRun(const HuntCrossley& obj, unsigned long seed, double peak_force_n = -1.0,
                  double sigma = kSigmaTorque)
        : obj_(&obj), rng_(seed), noise_(0.0, sigma) {
        std::uniform_real_distribution<double> u(0.0, 1.0);
        contact_angle_ = 0.6 + 0.4 * u(rng_);
        const double force = peak_force_n > 0.0 ? peak_force_n : 1.7 + 0.3 * u(rng_);
        x_peak_ = std::pow(force * kLeverM / obj.k, 1.0 / obj.n);
        approach_ = 150;
        load_ = 500 + static_cast<int>(200 * u(rng_));
        hold_ = 300 + static_cast<int>(200 * u(rng_));
        release_ = 200;
        v_approach_ = 0.3;  // rad/s closing before the touch
    }
    int ticks() const { return approach_ + load_ + hold_ + release_; }
    int contact_tick() const { return approach_; }
    double contact_angle() const { return contact_angle_; }
    double x_peak() const { return x_peak_; }

    struct Sample { double angle, x, x_dot, torque_true, torque; };
    Sample sample(int i) {
        Sample s{};
        double x = 0.0, xd = 0.0;
        const double dt = 1e-3;
        if (i < approach_) {
            x = -v_approach_ * (approach_ - i) * dt;
            xd = v_approach_;
        } else if (i < approach_ + load_) {
            const double T = load_ * dt, t = (i - approach_) * dt;
            x = x_peak_ * 0.5 * (1.0 - std::cos(kPiD * t / T)) + 0.0;
            xd = x_peak_ * 0.5 * kPiD / T * std::sin(kPiD * t / T);
            // blend the approach speed into the start so the finger does not stop at the touch
            const double w = std::exp(-t / 0.05);
            x += w * v_approach_ * t;
            xd += w * v_approach_ * (1.0 - t / 0.05);
        } else if (i < approach_ + load_ + hold_) {
            x = x_peak_;
        } else {
            const double T = release_ * dt, t = (i - approach_ - load_ - hold_) * dt;
            x = x_peak_ * 0.5 * (1.0 + std::cos(kPiD * t / T)) - 0.02 * t / T;
            xd = -x_peak_ * 0.5 * kPiD / T * std::sin(kPiD * t / T) - 0.02 / T;
        }
        s.x = x;
        s.x_dot = xd;
        s.angle = std::round((contact_angle_ + x) / kEncoderLsb) * kEncoderLsb;
        s.torque_true = hc_torque(*obj_, x, xd);
        s.torque = quantise_torque(s.torque_true + noise_(rng_));
        return s;
    }

private:
    static constexpr double kPiD = 3.14159265358979323846;
    const HuntCrossley* obj_;  // in an ObjectTable that outlives the run
    std::mt19937_64 rng_;
    std::normal_distribution<double> noise_;
    double contact_angle_, x_peak_, v_approach_;
    int approach_, load_, hold_, release_;
};

}  // namespace teleop::control::testdata
