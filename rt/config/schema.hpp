// The table of keys: path, type, where the value goes, and its range. One row per key, so the
// parser, the unknown-key check and the docs check all read the same list.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "rt/config/config.hpp"

namespace teleop::config::detail {

enum class Type : std::uint8_t {
    kDouble, kInt, kUint32, kPort, kBool, kString, kPath, kIpv4, kChoice, kHand, kFalcon, kObjectList
};

struct Choice {
    const char* name;
    int value;
};

struct Spec {
    const char* path;
    Type type;
    void* field;
    double lo = 0, hi = 0;     // numeric range, inclusive
    const char* range = "";    // how the range reads in a message ("an integer >= 1")
    std::vector<Choice> choices{};
    std::function<void(int)> set_choice{};
    bool required = false;
    int required_role = -1;    // -1 both, else static_cast<int>(Role) that needs it
};

std::vector<Spec> schema(TeleopConfig& c);

}  // namespace teleop::config::detail
