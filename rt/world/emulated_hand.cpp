#include "rt/world/emulated_hand.hpp"

#include <utility>

#include "rt/config/config.hpp"

namespace teleop::world {

bool load_world_objects(const config::TeleopConfig& cfg, hand_emu::ObjectTable* table,
                        std::vector<std::uint32_t>* trials, std::string* error) {
    if (!hand_emu::load_objects(cfg.emulation.objects_file, table, error)) return false;
    trials->clear();
    for (const std::string& name : cfg.emulation.objects) {
        const hand_emu::HuntCrossley* o = table->find(name);
        if (o == nullptr) {
            *error = cfg.source + ": key 'emulation.objects': names an unknown object \"" + name + "\"; " +
                     table->source() + " has: " + table->names();
            return false;
        }
        trials->push_back(table->id_of(o));
    }
    return true;
}

EmulatedHand::EmulatedHand(const hand_emu::HandEmuConfig& cfg, hand_emu::ObjectTable objects,
                           std::vector<std::uint32_t> trials)
    : objects_(std::move(objects)), bus_(), host_(bus_), hand_(bus_, cfg), trials_(std::move(trials)) {
    host_.add_filter(0x000, 0x3E0, true);  // replies only: FROM != 0 (the host's own id)
}

void EmulatedHand::place(std::uint32_t serial) noexcept {
    if (serial == serial_) return;
    serial_ = serial;
    if (serial != 0 && next_ != 0) {
        object_ = next_;
        next_ = 0;
    } else {
        const std::size_t i = serial == 0 ? trials_.size() : serial - 1;
        object_ = i < trials_.size() ? trials_[i] : 0;
    }
    hand_.place_object(objects_.by_id(object_));
}

bool EmulatedHand::place_next(const char* name) noexcept {
    const hand_emu::HuntCrossley* o = objects_.find(name);
    if (o == nullptr) return false;
    next_ = objects_.id_of(o);
    return true;
}

void EmulatedHand::swap_to(std::uint32_t id) noexcept {
    object_ = id;
    hand_.place_object(objects_.by_id(id));
}

}  // namespace teleop::world
