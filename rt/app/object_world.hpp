// What the product's command handling knows of the emulated world: it can be asked to place a
// named object next. The world (rt/world/emulated_hand.hpp) implements it; the product never
// includes the world, and on the rig there is none (a null ObjectWorld*).
#pragma once

#include <cstdint>

namespace teleop::app {

class ObjectWorld {
public:
    virtual ~ObjectWorld() = default;
    // The object placed at the next placement, instead of the trial list's, once; false when the
    // world has no object of that name (kebab-case names as in emulation.objects).
    virtual bool place_next(const char* name) noexcept = 0;
    // Ids: 1-based positions in the world's objects file (emulation.objects_file), 0 none / the list's.
    virtual std::uint8_t placed_object() const noexcept = 0;
    virtual std::uint8_t next_object() const noexcept = 0;
};

}  // namespace teleop::app
