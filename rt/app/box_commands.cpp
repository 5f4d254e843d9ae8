#include "rt/app/box_commands.hpp"


namespace teleop::app {

using ipc::command::CommandRecord;
using ipc::command::Kind;
using ipc::command::Reason;

Reason BoxCommands::common(const CommandRecord& r) noexcept {
    switch (static_cast<Kind>(r.kind)) {
        case Kind::stop:
            stop_.store(true, std::memory_order_relaxed);
            return Reason::accepted;
        case Kind::status: return Reason::accepted;
        case Kind::precontact:
        case Kind::mapping:
        case Kind::kp:
        case Kind::object: return kUndecided;
        case Kind::none: break;
    }
    return Reason::unknown_kind;
}

Reason MasterCommands::apply(const CommandRecord& r) noexcept {
    const Reason c = common(r);
    if (c != kUndecided) return c;
    switch (static_cast<Kind>(r.kind)) {
        case Kind::precontact: {
            const MasterView& v = control_.view();
            if (!v.link_up) return Reason::wrong_state;  // nothing to touch without the slave
            const control::PreContactState s = v.precontact;
            if (s == control::PreContactState::approach || s == control::PreContactState::contact ||
                s == control::PreContactState::release)
                return Reason::wrong_state;  // one is running: SIGUSR1 restarts, a command does not
            control_.request_precontact();
            return Reason::accepted;
        }
        case Kind::mapping:
            if (r.value != ipc::command::kMappingConstant && r.value != ipc::command::kMappingVariable)
                return Reason::out_of_range;
            control_.set_variable_mapping(r.value == ipc::command::kMappingVariable);
            return Reason::accepted;
        case Kind::kp:
            // an explicit k_p is the constant mapping's (Exp. 1); the variable one sets its own
            if (control_.variable_mapping()) return Reason::wrong_state;
            if (!(r.value >= mapping_.kp_min_deg_per_m && r.value <= mapping_.kp_max_deg_per_m))
                return Reason::out_of_range;
            control_.set_constant_kp(r.value * control::kRadPerDeg);
            return Reason::accepted;
        case Kind::object: return Reason::not_this_box;
        default: return Reason::unknown_kind;
    }
}

Reason MasterCommands::handle(const CommandRecord& r, ipc::CommandState& state) noexcept {
    const Reason why = apply(r);
    state.box = ipc::command::kBoxMaster;
    state.variable_mapping = control_.variable_mapping() ? 1 : 0;
    state.precontact = static_cast<std::uint8_t>(control_.view().precontact);
    state.k_p_deg_per_m = control_.kp_target() / control::kRadPerDeg;
    state.kp_min_deg_per_m = mapping_.kp_min_deg_per_m;
    state.kp_max_deg_per_m = mapping_.kp_max_deg_per_m;
    return why;
}

Reason SlaveCommands::handle(const CommandRecord& r, ipc::CommandState& state) noexcept {
    state.box = ipc::command::kBoxSlave;
    Reason why = common(r);
    if (why == kUndecided) {
        if (static_cast<Kind>(r.kind) != Kind::object) why = Reason::not_this_box;
        else if (world_ == nullptr) why = Reason::no_world;
        else why = world_->place_next(r.object) ? Reason::accepted : Reason::unknown_object;
    }
    if (world_ != nullptr) {
        state.placed_object = world_->placed_object();
        state.next_object = world_->next_object();
    }
    return why;
}

}  // namespace teleop::app
