// The object library: the paper's five objects as Hunt-Crossley contacts, the ground truth the
// estimator is scored against. Parameters and the reason for each are in docs/objects.md.
#pragma once

namespace teleop::hand_emu {

enum class ObjectId { kNone, kPlushDoll, kOceanBall, kTennisBall, kToyEgg, kWaterBottle };

struct HuntCrossley {
    const char* name;
    double k;       // N·m/rad^n
    double lambda;  // N·m·s/rad^(n+1)
    double n;
    double contact_angle[3];  // inner-link angle [rad] where F1, F2, F3 first touch
};

// Eq. (4): τ = k·xⁿ + λ·xⁿ·ẋ for x > 0, never pulling (τ >= 0).
double contact_torque(const HuntCrossley& o, double x, double xdot) noexcept;

const HuntCrossley* find_object(ObjectId id) noexcept;  // nullptr for kNone
const char* object_name(ObjectId id) noexcept;
inline constexpr ObjectId kAllObjects[] = {ObjectId::kPlushDoll, ObjectId::kOceanBall,
                                           ObjectId::kTennisBall, ObjectId::kToyEgg,
                                           ObjectId::kWaterBottle};

}  // namespace teleop::hand_emu
