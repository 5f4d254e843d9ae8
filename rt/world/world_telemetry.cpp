#include "rt/world/world_telemetry.hpp"

namespace teleop::world {
namespace {

constexpr ipc::ChannelRow kWorld{"world", 1000.0, 8192};

}  // namespace

void add_world_channel(ipc::Schema& schema) { TELEOP_TM_ADD_FIELDS(schema, kWorld, WorldSample, TELEOP_WORLD_SAMPLE); }

std::vector<ipc::FieldDoc> world_field_docs() {
    std::vector<ipc::FieldDoc> out;
    TELEOP_TM_ADD_DOCS(out, kWorld, TELEOP_WORLD_SAMPLE);
    return out;
}

}  // namespace teleop::world
