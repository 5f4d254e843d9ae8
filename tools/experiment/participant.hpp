// The simulated participant (issue 11 §3), a model with one free parameter.
//
// Senses: per grasp, the felt stiffness K_m at the grip (the slope of the force the Falcon puts on
// the hand against the grip's displacement: the world's ground truth, rt/world/felt_stiffness.hpp)
// and, in training only, the object's picture on the screen (its label). Nothing inside the product.
//
// Percept: per grasp, ψ = ln K_m + ε, ε ~ N(0, σ²) (Weber's law: noise constant in log stiffness;
// anchors §A2); a presentation's percept is the mean over its grasps (the paper's participants
// grasped "repeatedly", §4.1.2). σ is fitted on Exp. 1 only (70 % change detected 91 %, §4.1.3) and
// used untouched in Exp. 2.
//
// Exp. 1: answers the interval with the larger percept.
// Exp. 2: remembers the mean training percept of the two training objects (ocean ball, tennis
// ball). The two it never felt are placed where the screen says they are: the order (Fig. 9) and
// neighbours at least the K_MRC apart (§4.2.2: "larger than 70 %"), i.e. ln 1.7 softer than the
// ocean ball and ln 1.7 harder than the tennis ball. It grasps until one object's posterior
// (Gaussian around each remembered percept, the standard error of its running mean, flat prior)
// reaches `decide_at`, or until `max_grasps`, and names the nearest. Memory noise σ_m (Durlach &
// Braida 1969) is a second parameter, 0 unless a run says otherwise; when set, each trial's
// remembered percepts are drawn around the trained ones with it.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <vector>

namespace teleop::experiment {

struct ParticipantConfig {
    double sigma = 0.28;            // per-grasp noise in ln K_m (the fitted parameter)
    double memory_sigma = 0.0;      // identification memory noise (off by default)
    int grasps_2afc = 3;            // grasps per interval in Exp. 1
    int max_grasps = 8;             // per identification trial
    double decide_at = 0.91;        // posterior that ends an identification trial
    double untrained_ratio = 1.7;   // the screen's neighbour spacing for the objects not trained on
};

// Felt values of one presentation, grasp by grasp (k_m <= 0: that grasp gave no clean loading
// run; a person grasps again, so it costs its time and carries no percept).
struct Felt {
    std::vector<double> k_m;         // N/m
    std::vector<double> duration_s;  // s per grasp
};

// The four objects of Exp. 2 in the screen's order, softest first (Fig. 9); the training pair.
inline constexpr int kObjects = 4;
inline constexpr std::array<int, 2> kTraining{1, 2};

struct Decision {
    int answer = -1;     // object index (Exp. 2) or interval 1/2 (Exp. 1)
    int grasps = 0;      // grasps used (valid or not)
    double time_s = 0;   // their duration
    double percept = 0;  // the mean percept the answer rests on
};

class Participant {
public:
    Participant(const ParticipantConfig& c, std::uint64_t seed) : c_(c), rng_(seed) {}
    const ParticipantConfig& config() const noexcept { return c_; }

    double grasp(double k_m);  // one grasp's percept
    // Exp. 1: which interval felt stiffer (1 or 2), from the first grasps_2afc grasps of each.
    Decision choose_stiffer(const Felt& first, const Felt& second);

    // Exp. 2 training: labelled grasps of a training object add to its memory.
    void train(int object, const Felt& felt);
    void forget() noexcept { memory_sum_ = {}; memory_n_ = {}; }
    // The remembered percepts of the four objects (the two untrained placed by the screen's order).
    std::array<double, kObjects> prototypes() const noexcept;
    // Identify among `candidates` (object indices) by grasping until decided.
    Decision identify(const Felt& felt, const std::vector<int>& candidates);

private:
    double mean_percept(const Felt& f, int grasps, int* used, double* time);
    ParticipantConfig c_;
    std::mt19937_64 rng_;
    std::normal_distribution<double> unit_{0.0, 1.0};
    std::array<double, kObjects> memory_sum_{};
    std::array<int, kObjects> memory_n_{};
};

}  // namespace teleop::experiment
