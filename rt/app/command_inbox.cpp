#include "rt/app/command_inbox.hpp"

namespace teleop::app {

using namespace ipc::command;

void CommandedLoop::attach(ipc::CommandRing& ring, ipc::ChannelWriter* acks) noexcept {
    acks_ = acks;
    drain_.emplace(ring, handler_, acks);
}

void CommandedLoop::step(rt::Nanos now) noexcept {
    if (drain_) drain_->drain(now);
    CommandRecord r;
    for (std::uint32_t i = 0; i < kDrainPerTick && inbox_.try_pop(r); ++i) {
        ipc::CommandState state;
        const Reason why = handler_.handle(r, state);
        inbox_counters_.count(why);
        if (acks_ != nullptr) acks_->write_as(ipc::acknowledge(now, r, why, state, counters()));
    }
    inner_.step(now);
}

ipc::CommandCounters CommandedLoop::counters() const noexcept {
    ipc::CommandCounters c = inbox_counters_;
    if (drain_) {
        c.accepted += drain_->counters().accepted;
        c.refused += drain_->counters().refused;
        c.malformed += drain_->counters().malformed;
    }
    return c;
}

}  // namespace teleop::app
