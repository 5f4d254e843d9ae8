// The emulated world's objects as Hunt-Crossley contacts, the ground truth the estimator is scored
// against. Their numbers live in one data file (tools/deploy/objects.toml, docs/objects.md), read
// once at start-up: loading allocates and may fail; contact_torque() is what the physics calls.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace teleop::hand_emu {

struct HuntCrossley {
    std::string name;   // kebab-case id, as configs and commands name it ("tennis-ball")
    std::string label;  // the paper's name ("tennis ball")
    double k = 0;       // N·m/rad^n
    double lambda = 0;  // N·m·s/rad^(n+1)
    double n = 0;
    std::array<double, 3> contact_angle{};  // inner-link angle [rad] where F1, F2, F3 first touch
    struct Provenance {
        std::string k, n, lambda, contact_angle;
    } provenance;  // where each number comes from
};

// Eq. (4): τ = k·xⁿ + λ·xⁿ·ẋ for x > 0, never pulling (τ >= 0).
double contact_torque(const HuntCrossley& o, double x, double xdot) noexcept;

// One object file: its objects in file order. An object's id is its 1-based position (0 = none),
// the number telemetry carries.
class ObjectTable {
public:
    const std::string& source() const noexcept { return source_; }
    const std::vector<HuntCrossley>& objects() const noexcept { return objects_; }
    const HuntCrossley* find(std::string_view name) const noexcept;  // nullptr if not in the file
    const HuntCrossley* by_id(std::uint32_t id) const noexcept;      // nullptr for 0 or past the end
    std::uint32_t id_of(const HuntCrossley* o) const noexcept;       // 0 for nullptr
    std::string names() const;  // "plush-doll, ocean-ball, ..." for messages

private:
    friend bool parse_objects(std::string_view, const std::string&, ObjectTable*, std::string*);
    std::string source_;
    std::vector<HuntCrossley> objects_;
};

// Reads and validates an object file. On failure *error holds one line per problem, each as
// "FILE:LINE: key 'object[I].KEY' (NAME): what is wrong, got X" (docs/objects.md).
bool load_objects(const std::string& path, ObjectTable* out, std::string* error);
// The same on text in memory; `source` is what the messages call the file.
bool parse_objects(std::string_view text, const std::string& source, ObjectTable* out, std::string* error);

}  // namespace teleop::hand_emu
