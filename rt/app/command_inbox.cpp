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
        CommandAck ack{};
        ack.t_ns = now;
        ack.seq = r.seq;
        ack.kind = static_cast<std::uint8_t>(r.kind < kKinds ? r.kind : 0);
        ack.value = r.value;
        const Reason why = handler_.handle(r, ack);
        ack.reason = static_cast<std::uint8_t>(why);
        if (why == Reason::accepted) ++inbox_counters_.accepted;
        else ++inbox_counters_.refused;
        const ipc::CommandCounters c = counters();
        ack.accepted = c.accepted;
        ack.refused = c.refused;
        ack.malformed = c.malformed;
        if (acks_ != nullptr) acks_->write_as(ack);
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
