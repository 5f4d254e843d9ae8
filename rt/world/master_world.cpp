#include "rt/world/master_world.hpp"

#include "rt/app/box_loops.hpp"

namespace teleop::world {

std::unique_ptr<MasterWorld> MasterWorld::create(const config::TeleopConfig& cfg, DemoOperatorConfig demo,
                                                 std::string*) {
    falcon_emu::EmulatorConfig ec;
    ec.seed = cfg.emulation.seed;
    ec.firmware_loaded = true;  // the project ships no firmware: the emulated DSP already runs it
    std::unique_ptr<MasterWorld> w(new MasterWorld(ec));
    if (cfg.emulation.op == config::Operator::kExp2) {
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

// The person: looks at the station (the view of the master's last tick), moves the hand, presses.
void MasterWorld::operate() noexcept {
    app::MasterView v;
    if (operator_ == nullptr || view_ == nullptr || !app::latest(*view_, v)) return;
    const OperatorAction a = operator_->tick(v);
    device_.set_hand_reference(falcon::Vec3(a.reference[0], a.reference[1], a.reference[2]));
    device_.set_buttons(a.buttons);
    if (a.start_precontact && inbox_ != nullptr) {
        ipc::command::CommandRecord r{};
        r.kind = static_cast<std::uint32_t>(ipc::command::Kind::precontact);  // seq 0: not the ring's
        if (!inbox_->try_push(r)) ++commands_dropped_;
    }
    if (operator_->finished()) script_done_.store(true, std::memory_order_relaxed);
}

}  // namespace teleop::world
