// The emulated world's own telemetry channel, "world" (docs/telemetry.md): the physics' ground
// truth, for scoring and plots, never in a product message. Written by the world's step, on the
// device loop's thread, every tick; present in the segment only when the box runs a world.
#pragma once

#include <cstdint>

#include "ipc/telemetry_schema.hpp"

namespace teleop::world {

struct WorldSample {
    std::int64_t t_ns;
    std::uint32_t object;               // id of the object in the hand: 1-based position in the objects file, 0 none
    std::uint32_t placed;               // objects the experimenter placed so far
    double true_tau1, true_tau2, true_tau3;  // N·m, the physics' joint torque
    double true_q1, true_q2, true_q3;        // rad, the physics' inner-link angle
};

// Adds the "world" channel to a box's schema.
void add_world_channel(ipc::Schema& schema);

}  // namespace teleop::world
