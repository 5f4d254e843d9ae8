#include "drivers/hand_emu/objects.hpp"

#include <cmath>

namespace teleop::hand_emu {
namespace {

// n = 1.5 for all: Hertzian contact of a rounded fingertip on a curved surface. k follows the
// paper's order (plush doll < ocean ball < tennis ball < plastic toy egg, §4.2.1) in a scale where
// the paper's K_s = 100·k, so Eq. (14)'s median 400 falls between ocean ball and tennis ball; the
// neighbour ratios make doll/ocean and tennis/egg hard to tell apart at constant mapping (< 70 %,
// §4.2.3) and every pair > 70 % apart with Eq. (14). docs/objects.md has the arithmetic.
constexpr HuntCrossley kObjects[] = {
    {"plush doll", 2.5, 0.75, 1.5, {0.45, 0.45, 0.50}},
    {"ocean ball", 3.2, 0.16, 1.5, {0.75, 0.75, 0.80}},
    {"tennis ball", 5.6, 0.45, 1.5, {0.80, 0.80, 0.85}},
    {"plastic toy egg", 7.3, 0.15, 1.5, {0.90, 0.90, 0.95}},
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
