#include "ipc/command_drain.hpp"

namespace teleop::ipc {

using namespace command;

namespace {

// Commands are rare: 64 acknowledgements are minutes of an experimenter's typing.
constexpr ChannelRow kCommand{"command", 0.0, 64};

}  // namespace

void add_command_channel(Schema& schema) { TELEOP_TM_ADD_FIELDS(schema, kCommand, CommandAck, TELEOP_COMMAND_ACK); }

std::vector<FieldDoc> command_field_docs() {
    std::vector<FieldDoc> out;
    TELEOP_TM_ADD_DOCS(out, kCommand, TELEOP_COMMAND_ACK);
    return out;
}

CommandAck acknowledge(rt::Nanos now, const CommandRecord& record, Reason why, const CommandState& state,
                       const CommandCounters& totals) noexcept {
    CommandAck ack{};
    TELEOP_TM_FILL(ack, TELEOP_COMMAND_ACK);
    return ack;
}

void CommandDrain::drain(rt::Nanos now) noexcept {
    for (std::uint32_t i = 0; i < kDrainPerTick; ++i) {
        CommandRecord r;
        const CommandRing::Poll p = ring_.poll(r);
        if (p == CommandRing::Poll::empty) return;
        CommandState state;
        Reason why = Reason::malformed;
        if (p == CommandRing::Poll::malformed) {
            ++counters_.malformed;
            handler_.handle(CommandRecord{}, state);  // kind none: refused, but the state is filled
        } else {
            why = handler_.handle(r, state);
        }
        counters_.count(why);
        if (acks_ != nullptr) acks_->write_as(acknowledge(now, r, why, state, counters_));
    }
}

}  // namespace teleop::ipc
