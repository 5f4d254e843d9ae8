#include "ipc/command_drain.hpp"

#include <cstddef>

namespace teleop::ipc {

using namespace command;

void add_command_channel(Schema& schema) {
    // Commands are rare: 64 acknowledgements are minutes of an experimenter's typing.
    auto& ch = schema.channel("command", 0.0, 64);
    ch.sample_size(sizeof(CommandAck));
    TELEOP_TELEMETRY_FIELD(ch, CommandAck, t_ns, "ns");
    TELEOP_TELEMETRY_FIELD(ch, CommandAck, seq, "");
    TELEOP_TELEMETRY_FIELD(ch, CommandAck, kind, "");
    TELEOP_TELEMETRY_FIELD(ch, CommandAck, reason, "");
    TELEOP_TELEMETRY_FIELD(ch, CommandAck, variable_mapping, "");
    TELEOP_TELEMETRY_FIELD(ch, CommandAck, precontact, "");
    TELEOP_TELEMETRY_FIELD(ch, CommandAck, placed_object, "");
    TELEOP_TELEMETRY_FIELD(ch, CommandAck, next_object, "");
    TELEOP_TELEMETRY_FIELD(ch, CommandAck, box, "");
    TELEOP_TELEMETRY_FIELD(ch, CommandAck, value, "");
    TELEOP_TELEMETRY_FIELD(ch, CommandAck, k_p_deg_per_m, "deg/m");
    TELEOP_TELEMETRY_FIELD(ch, CommandAck, kp_min_deg_per_m, "deg/m");
    TELEOP_TELEMETRY_FIELD(ch, CommandAck, kp_max_deg_per_m, "deg/m");
    TELEOP_TELEMETRY_FIELD(ch, CommandAck, accepted, "");
    TELEOP_TELEMETRY_FIELD(ch, CommandAck, refused, "");
    TELEOP_TELEMETRY_FIELD(ch, CommandAck, malformed, "");
}

void CommandDrain::drain(rt::Nanos now) noexcept {
    for (std::uint32_t i = 0; i < kDrainPerTick; ++i) {
        CommandRecord r;
        const CommandRing::Poll p = ring_.poll(r);
        if (p == CommandRing::Poll::empty) return;
        CommandAck ack{};
        ack.t_ns = now;
        ack.seq = r.seq;
        ack.kind = static_cast<std::uint8_t>(r.kind < kKinds ? r.kind : 0);
        ack.value = r.value;
        Reason why = Reason::malformed;
        if (p == CommandRing::Poll::malformed) {
            ++counters_.malformed;
            handler_.handle(CommandRecord{}, ack);  // kind none: refused, but the state is filled
        } else {
            why = handler_.handle(r, ack);
        }
        ack.reason = static_cast<std::uint8_t>(why);
        if (why == Reason::accepted) ++counters_.accepted;
        else ++counters_.refused;
        ack.accepted = counters_.accepted;
        ack.refused = counters_.refused;
        ack.malformed = counters_.malformed;
        if (acks_ != nullptr) acks_->write_as(ack);
    }
}

}  // namespace teleop::ipc
