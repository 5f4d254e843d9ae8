#include "drivers/hand_emu/objects.hpp"

#include <cmath>

namespace teleop::hand_emu {
namespace {

// n = 1.5 for all: Hertzian contact of a rounded fingertip pad on a curved surface. The k ratios
// follow the paper's ranking (plush doll < ocean ball < tennis ball < plastic toy egg, §4.2.1) with
// the median at 4.0 N·m/rad^1.5 (the paper's "400" divided by 100, docs/objects.md); neighbours
// doll/ocean and tennis/egg are close (hard to tell apart with constant mapping, §4.2.3).
constexpr HuntCrossley kObjects[] = {
    {"plush doll", 2.5, 0.75, 1.5, {0.55, 0.55, 0.60}},
    {"ocean ball", 3.2, 0.16, 1.5, {0.45, 0.45, 0.50}},
    {"tennis ball", 5.2, 0.42, 1.5, {0.80, 0.80, 0.85}},
    {"plastic toy egg", 6.8, 0.14, 1.5, {0.90, 0.90, 0.95}},
    {"water-filled bottle", 9.0, 1.35, 1.5, {0.70, 0.70, 0.75}},
};

}  // namespace

double contact_torque(const HuntCrossley& o, double x, double xdot) noexcept {
    if (!(x > 0.0)) return 0.0;
    const double xn = std::pow(x, o.n);
    const double tau = o.k * xn + o.lambda * xn * xdot;
    return tau > 0.0 ? tau : 0.0;
}

const HuntCrossley* find_object(ObjectId id) noexcept {
    switch (id) {
        case ObjectId::kNone: return nullptr;
        case ObjectId::kPlushDoll: return &kObjects[0];
        case ObjectId::kOceanBall: return &kObjects[1];
        case ObjectId::kTennisBall: return &kObjects[2];
        case ObjectId::kToyEgg: return &kObjects[3];
        case ObjectId::kWaterBottle: return &kObjects[4];
    }
    return nullptr;
}

const char* object_name(ObjectId id) noexcept {
    const HuntCrossley* o = find_object(id);
    return o ? o->name : "none";
}

}  // namespace teleop::hand_emu
