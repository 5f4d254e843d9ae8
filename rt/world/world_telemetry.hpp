// The emulated world's own telemetry channel, "world" (docs/teleopd.md): the physics' ground
// truth, for scoring and plots, never in a product message. Written by the world's step, on the
// device loop's thread, every tick; present in the segment only when the box runs a world.
#pragma once

#include <cstdint>
#include <vector>

#include "ipc/telemetry_record.hpp"

// The record, declared once (format: ipc/telemetry_record.hpp). Published by
// SlaveWorld::publish(now): hand_ the emulated hand, placed_ the placements, truth[d] digit d's
// ground truth.
#define TELEOP_WORLD_SAMPLE(F, A, P)                                                                              \
    F(std::int64_t, t_ns, now, "ns", "the device tick's monotonic time")                                          \
    F(std::uint32_t, object, hand_.object(), "", "the object in the hand: its 1-based position in the objects file, 0 none") \
    F(std::uint32_t, placed, placed_.load(std::memory_order_relaxed), "", "objects the experimenter placed so far") \
    F(double, true_tau1, truth[0].torque, "N*m", "F1 joint torque, the physics' (through the drive)")             \
    F(double, true_tau2, truth[1].torque, "N*m", "F2 joint torque, the physics'")                                 \
    F(double, true_tau3, truth[2].torque, "N*m", "F3 joint torque, the physics'")                                 \
    F(double, true_q1, truth[0].angle, "rad", "F1 inner-link angle, the physics'")                                    \
    F(double, true_q2, truth[1].angle, "rad", "F2 inner-link angle, the physics'")                                    \
    F(double, true_q3, truth[2].angle, "rad", "F3 inner-link angle, the physics'")

namespace teleop::world {

struct WorldSample { TELEOP_TM_STRUCT(TELEOP_WORLD_SAMPLE) };

// Adds the "world" channel to a box's schema.
void add_world_channel(ipc::Schema& schema);
// Its rows of docs/teleopd.md's field tables.
std::vector<ipc::FieldDoc> world_field_docs();

}  // namespace teleop::world
