#include "rt/world/world_telemetry.hpp"

namespace teleop::world {

void add_world_channel(ipc::Schema& schema) {
    auto& ch = schema.channel("world", 1000.0, 8192);
    ch.sample_size(sizeof(WorldSample));
    TELEOP_TELEMETRY_FIELD(ch, WorldSample, t_ns, "ns");
    TELEOP_TELEMETRY_FIELD(ch, WorldSample, object, "");
    TELEOP_TELEMETRY_FIELD(ch, WorldSample, placed, "");
    TELEOP_TELEMETRY_FIELD(ch, WorldSample, true_tau1, "N*m");
    TELEOP_TELEMETRY_FIELD(ch, WorldSample, true_tau2, "N*m");
    TELEOP_TELEMETRY_FIELD(ch, WorldSample, true_tau3, "N*m");
    TELEOP_TELEMETRY_FIELD(ch, WorldSample, true_q1, "rad");
    TELEOP_TELEMETRY_FIELD(ch, WorldSample, true_q2, "rad");
    TELEOP_TELEMETRY_FIELD(ch, WorldSample, true_q3, "rad");
}

}  // namespace teleop::world
