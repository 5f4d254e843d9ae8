#include "rt/world/master_world.hpp"

#include "rt/app/box_loops.hpp"

namespace teleop::world {

std::unique_ptr<MasterWorld> MasterWorld::create(const config::TeleopConfig& cfg, DemoOperatorConfig demo,
                                                 std::string*) {
    // emulation.conditions (the parser accepts only "variable" and "constant"); missing: variable
    for (std::size_t i = 0; i < cfg.emulation.conditions.size() && i < demo.plan.size(); ++i)
        if (cfg.emulation.conditions[i] == "constant") demo.plan[i].condition = Condition::kConstant;
    falcon_emu::EmulatorConfig ec;
    ec.seed = cfg.emulation.seed;
    ec.firmware_loaded = true;  // the project ships no firmware: the emulated DSP already runs it
    std::unique_ptr<MasterWorld> w(new MasterWorld(ec));
    if (cfg.emulation.op != config::Operator::kNone) {
        demo.sets_mapping = cfg.emulation.op == config::Operator::kExp2;
        demo.button_of = app::MasterControlConfig{}.button_of;  // the station's buttons (docs/mapping.md)
        demo.trials = cfg.emulation.trials;
        demo.tick_s = rt::to_seconds(app::tick_period(cfg.rt));
        w->operator_ = std::make_unique<DemoOperator>(demo);
    }
    return w;
}

app::MasterOptions MasterWorld::options() noexcept {
    app::MasterOptions o;
    o.opener = &opener_;
    o.clock = this;
    return o;
}

void MasterWorld::step(rt::Nanos now) noexcept {
    const rt::Nanos t = device_time(now);
    operate();
    device_.step(t);
}

void MasterWorld::command(ipc::command::Kind kind, double value) noexcept {
    if (inbox_ == nullptr) return;
    ipc::command::CommandRecord r{};
    r.kind = static_cast<std::uint32_t>(kind);  // seq 0: not the ring's
    r.value = value;
    if (!inbox_->try_push(r)) ++commands_dropped_;
}

// The person: looks at the station (the view of the master's last tick), moves the hand, presses.
void MasterWorld::operate() noexcept {
    app::MasterView v;
    if (operator_ == nullptr || view_ == nullptr || !app::latest(*view_, v)) return;
    // the force on the hand against +z: the Falcon pushes back on a squeeze along -z
    const GripFeel grip{device_.true_position().z(), -device_.applied_force().z()};
    const OperatorAction a = operator_->tick(v, grip);
    device_.set_hand_reference(falcon::Vec3(a.reference[0], a.reference[1], a.reference[2]) + displacement_);
    device_.set_buttons(a.buttons);
    // the station's commands, in order (mapping before kp: kp is refused under the variable mapping)
    if (a.set_mapping)
        command(ipc::command::Kind::mapping, a.variable_mapping ? ipc::command::kMappingVariable : ipc::command::kMappingConstant);
    if (a.kp_deg_per_m > 0) command(ipc::command::Kind::kp, a.kp_deg_per_m);
    if (a.start_precontact) command(ipc::command::Kind::precontact, 0.0);
    if (operator_->finished()) script_done_.store(true, std::memory_order_relaxed);
}

}  // namespace teleop::world
