#include "drivers/hand_emu/objects.hpp"

#include <cmath>

namespace teleop::hand_emu {

double contact_torque(const HuntCrossley& o, double x, double xdot) noexcept {
    if (!(x > 0.0)) return 0.0;
    const double xn = std::pow(x, o.n);
    const double tau = o.k * xn + o.lambda * xn * xdot;
    return tau > 0.0 ? tau : 0.0;
}

const HuntCrossley* ObjectTable::find(std::string_view name) const noexcept {
    for (const HuntCrossley& o : objects_)
        if (o.name == name) return &o;
    return nullptr;
}

const HuntCrossley* ObjectTable::by_id(std::uint32_t id) const noexcept {
    return id >= 1 && id <= objects_.size() ? &objects_[id - 1] : nullptr;
}

std::uint32_t ObjectTable::id_of(const HuntCrossley* o) const noexcept {
    for (std::size_t i = 0; i < objects_.size(); ++i)
        if (o == &objects_[i]) return static_cast<std::uint32_t>(i + 1);
    return 0;
}

std::string ObjectTable::names() const {
    std::string s;
    for (const HuntCrossley& o : objects_) s += (s.empty() ? "" : ", ") + o.name;
    return s;
}

}  // namespace teleop::hand_emu
