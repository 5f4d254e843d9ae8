// The fingertip strain gauge as the brief's shared convention defines it: joint torque plus white
// Gaussian noise σ = 0.02 N·m (the paper's 0.04 N·m accuracy read as 2σ), 12-bit quantisation over
// ±1 N·m (2 N·m / 4096 counts, mid-scale 2048), saturating at 0 and 4095. Seeded, never time-seeded.
#pragma once

#include <cstdint>
#include <random>

namespace teleop::hand_emu {

class StrainGauge {
public:
    static constexpr double kSigma = 0.02;
    static constexpr double kRange = 1.0;
    static constexpr int kMid = 2048;

    explicit StrainGauge(std::uint64_t seed, double sigma = kSigma) : rng_(seed), noise_(0.0, sigma) {}

    std::int32_t sample(double torque) noexcept {
        return quantise(torque + noise_(rng_));
    }
    static std::int32_t quantise(double torque) noexcept;

private:
    std::mt19937_64 rng_;
    std::normal_distribution<double> noise_;
};

}  // namespace teleop::hand_emu
