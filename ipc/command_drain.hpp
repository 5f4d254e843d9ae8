// The box side of the command channel: each tick the loop that owns a command takes at most
// command::kDrainPerTick records off the ring, hands each to its handler, and acknowledges every
// one (accepted, or refused with a reason) in the box's telemetry, "command" channel.
// The loop that owns the commands calls drain() on its own thread, just before its tick
// (app::CommandedLoop), so a handler may change the loop's state without atomics.
#pragma once

#include <vector>

#include "ipc/command_layout.hpp"
#include "ipc/command_ring.hpp"
#include "ipc/telemetry_record.hpp"
#include "ipc/telemetry_schema.hpp"
#include "ipc/telemetry_writer.hpp"
#include "rt/time.hpp"

namespace teleop::ipc {

// Adds the "command" channel (one CommandAck per record) to a box's telemetry schema.
void add_command_channel(Schema& schema);
// Its rows of the field table in docs/commands.md.
std::vector<FieldDoc> command_field_docs();

// The box's command-related state after a command, as its acknowledgement carries it.
struct CommandState {
    std::uint8_t box = 0;  // command::kBoxMaster / kBoxSlave
    std::uint8_t variable_mapping = 0, precontact = 0;  // master; precontact: control::PreContactState
    std::uint8_t placed_object = 0, next_object = 0;    // slave with the emulated hand: hand_emu::ObjectId
    double k_p_deg_per_m = 0.0, kp_min_deg_per_m = 0.0, kp_max_deg_per_m = 0.0;  // master
};

class CommandHandler {
public:
    virtual ~CommandHandler() = default;
    // Applies one well-formed record (any kind, known or not) or refuses it; fills `state` either
    // way. Real-time: no allocation, no blocking.
    virtual command::Reason handle(const command::CommandRecord& r, CommandState& state) noexcept = 0;
};

struct CommandCounters {
    std::uint64_t accepted = 0, refused = 0, malformed = 0;
    void count(command::Reason why) noexcept { ++(why == command::Reason::accepted ? accepted : refused); }
};

// The acknowledgement of `record`, from its one declaration (command_layout.hpp).
command::CommandAck acknowledge(rt::Nanos now, const command::CommandRecord& record, command::Reason why,
                                const CommandState& state, const CommandCounters& totals) noexcept;

class CommandDrain {
public:
    CommandDrain(CommandRing& ring, CommandHandler& handler, ChannelWriter* acks) noexcept
        : ring_(ring), handler_(handler), acks_(acks) {}
    // At most kDrainPerTick records; never blocks.
    void drain(rt::Nanos now) noexcept;
    const CommandCounters& counters() const noexcept { return counters_; }

private:
    CommandRing& ring_;
    CommandHandler& handler_;
    ChannelWriter* acks_;
    CommandCounters counters_;
};

}  // namespace teleop::ipc
