// The in-process side of the command channel: commands from inside the process (the emulated
// world's scripted operator, who presses what a person at the station would) on an SPSC ring the
// box drains like the shared-memory one (docs/commands.md), through the same handler and with the
// same acknowledgements. CommandedLoop wraps the loop that owns the commands: each tick, before the
// loop's own step, at most command::kDrainPerTick from each source.
#pragma once

#include <optional>

#include "ipc/command_drain.hpp"
#include "ipc/spsc_ring.hpp"
#include "rt/step.hpp"

namespace teleop::app {

using CommandInbox = ipc::SpscRing<ipc::command::CommandRecord, 8>;

class CommandedLoop final : public rt::Step {
public:
    CommandedLoop(rt::Step& inner, ipc::CommandHandler& handler, CommandInbox& inbox) noexcept
        : inner_(inner), handler_(handler), inbox_(inbox) {}
    // Start-up, before the loops run: the experimenter's ring and the acknowledgements' channel.
    void attach(ipc::CommandRing& ring, ipc::ChannelWriter* acks) noexcept;
    void step(rt::Nanos now) noexcept override;
    ipc::CommandCounters counters() const noexcept;

private:
    rt::Step& inner_;
    ipc::CommandHandler& handler_;
    CommandInbox& inbox_;
    ipc::ChannelWriter* acks_ = nullptr;
    ipc::CommandCounters inbox_counters_;
    std::optional<ipc::CommandDrain> drain_;  // the shared-memory ring, once attached
};

}  // namespace teleop::app
