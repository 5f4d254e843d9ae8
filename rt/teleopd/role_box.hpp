// The part of a role's BoxApp that is the same for both roles: the emulated world (when the config
// says the devices are emulated) is built first, the product is built with what the world gives
// it, then the world watches the product; and the calls the Box makes that go straight to the app.
// MasterBox (master_box.cpp) and SlaveBox (slave_box.cpp) add what differs.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "rt/teleopd/box_app.hpp"

namespace teleop::teleopd {

template <class App, class World>
class RoleBox : public BoxApp {
public:
    // make_world: () -> std::unique_ptr<World>, nullptr with *error set on failure.
    template <class MakeWorld>
    bool build(const config::TeleopConfig& cfg, bool emulated, MakeWorld make_world, std::string* error) {
        decltype(std::declval<World&>().options()) options{};
        if (emulated) {
            world_ = make_world();
            if (!world_) return false;
            options = world_->options();
        }
        app_ = App::create(cfg, options, error);
        if (!app_) return false;
        if (world_) world_->attach(*app_);
        return true;
    }

    std::string start() override { return app_->start(); }
    void attach_telemetry(ipc::ChannelWriter* control, ipc::ChannelWriter* link) noexcept override {
        app_->control().attach_telemetry(control, link);
    }
    void attach_commands(ipc::CommandRing& ring, ipc::ChannelWriter* acks) override { app_->attach_commands(ring, acks); }
    std::vector<rt::StepLoop> loops() override { return world_ ? world_->loops(app_->loops()) : app_->loops(); }
    void trip() noexcept override { app_->control().trip(); }
    bool device_fault() const noexcept override { return app_->control().device_fault(); }
    bool stop_requested() const noexcept override { return app_->stop_requested(); }
    const link::Endpoint& link() const noexcept override { return app_->link(); }

protected:
    std::unique_ptr<World> world_;  // built first; none on the rig
    std::unique_ptr<App> app_;
};

}  // namespace teleop::teleopd
