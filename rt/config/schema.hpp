// The table of keys: path, type, where the value goes, and its valid range. One row per key, so the
// parser, the unknown-key check, the range checks and the docs check all read the same list; the
// rules between keys (k_p min <= constant <= max, pre-contact cap <= grasp cap <= finger clamp, ...)
// are the second table here, relations().
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "drivers/falcon/force_limit.hpp"
#include "rt/config/config.hpp"

namespace teleop::config::detail {

// The hardware's safe limits: no cap or clamp can be configured above them.
// BH8-280 fingertip force "2 kg max" (paper §3.1; /work/shared/docs/barretthand-can.md: the strain
// gauge's ±1 N·m is "±2 kg at the fingertip ≈ 20 N at 5 cm"): 2 kg × g = 19.6 N.
inline constexpr double kHandFingerForceMaxN = 19.6;
// The Novint Falcon's maximum force: falcon::kMaxForceN (drivers/falcon/force_limit.hpp).

enum class Type : std::uint8_t {
    kDouble, kInt, kUint32, kPort, kBool, kString, kPath, kIpv4, kChoice, kHand, kFalcon, kObjectList,
    kConditionList, kNote, kDevice
};

struct Choice {
    const char* name;
    int value;
};

struct Spec {
    const char* path;
    Type type;
    void* field;
    double lo = 0, hi = 0;              // numeric range (kDouble, kInt, kUint32, kPort)
    bool lo_open = false, hi_open = false;
    const char* why = "";               // why the range ends there, when it is a hardware limit
    std::vector<Choice> choices{};
    std::function<void(int)> set_choice{};
    bool required = false;
    int required_role = -1;    // -1 both, else static_cast<int>(Role) that needs it
};

std::vector<Spec> schema(TeleopConfig& c);

// A rule between two number keys: key SIDE scale * other.
enum class Side : std::uint8_t { kAtLeast, kAbove, kAtMost, kBelow };
struct Relation {
    const char* key;
    Side side;
    const char* other;
    double scale = 1;
};
const std::vector<Relation>& relations();

bool is_numeric(Type t);
// "[0.1, 2]", "(0, 19.6]": the interval as messages and docs/config.md print it.
std::string interval(double lo, bool lo_open, double hi, bool hi_open);
// What docs/config.md's range column says for a key: its interval, then its relations
// ("[10, 5000], ≥ kp_min_deg_per_m"); "" for a key that is not a number.
std::string range_text(const Spec& s);
// "≥ kp_min_deg_per_m", "≥ 2·p0": one relation, naming `other` as briefly as is unambiguous.
std::string relation_text(const Relation& r);
// Numbers as the messages and the docs write them: 0.1, 5000, 1e6, 4294967295.
std::string number_text(double v);

}  // namespace teleop::config::detail
