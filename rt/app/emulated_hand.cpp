#include "rt/app/emulated_hand.hpp"

#include <iterator>
#include <utility>

#include "rt/config/config.hpp"

namespace teleop::app {

EmulatedHand::EmulatedHand(const hand_emu::HandEmuConfig& cfg, std::vector<hand_emu::ObjectId> objects)
    : bus_(), host_(bus_), hand_(bus_, cfg), objects_(std::move(objects)) {
    host_.add_filter(0x000, 0x3E0, true);  // replies only: FROM != 0 (the host's own id)
}

void EmulatedHand::place(std::uint32_t serial) noexcept {
    if (serial == serial_) return;
    serial_ = serial;
    if (serial != 0 && next_ != hand_emu::ObjectId::kNone) {
        hand_.place_object(next_);
        next_ = hand_emu::ObjectId::kNone;
        return;
    }
    const std::size_t i = serial == 0 ? objects_.size() : serial - 1;
    hand_.place_object(i < objects_.size() ? objects_[i] : hand_emu::ObjectId::kNone);
}

bool EmulatedHand::place_next(const char* name) noexcept {
    // config::kObjectNames are ids 1..5 of hand_emu::ObjectId (slave_app.cpp asserts it)
    for (std::size_t i = 0; i < std::size(config::kObjectNames); ++i) {
        const char* want = config::kObjectNames[i];
        std::size_t k = 0;
        while (want[k] != '\0' && (name[k] == want[k] || (name[k] == '-' && want[k] == '_'))) ++k;
        if (want[k] == '\0' && name[k] == '\0') {
            next_ = static_cast<hand_emu::ObjectId>(i + 1);
            return true;
        }
    }
    return false;
}

}  // namespace teleop::app
