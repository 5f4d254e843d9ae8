// The slave's BoxApp: app::SlaveApp, with the emulated hand and the experimenter
// (world::SlaveWorld, and its "world" telemetry channel) when `devices.hand = "emulated"`.
#include "rt/app/slave_app.hpp"
#include "rt/app/telemetry.hpp"
#include "rt/teleopd/role_box.hpp"
#include "rt/teleopd/exit_codes.hpp"
#include "rt/world/slave_world.hpp"
#include "rt/world/world_telemetry.hpp"

namespace teleop::teleopd {
namespace {

class SlaveBox final : public RoleBox<app::SlaveApp, world::SlaveWorld> {
public:
    bool build(const config::TeleopConfig& cfg, std::string* error, int* exit_code) {
        return RoleBox::build(cfg, cfg.hand.emulated, [&] {
            *exit_code = kConfig;  // the emulated world's objects file and names are config (exit 2)
            auto world = world::SlaveWorld::create(cfg, error);
            if (world) *exit_code = kLink;
            return world;
        }, error);
    }

    ipc::Schema schema() const override { return app::slave_schema(); }
    void add_world_channel(ipc::Schema& s) const override {
        if (world_) world::add_world_channel(s);
    }
    const char* control_channel() const override { return "slave"; }
    std::string attach_world_telemetry(ipc::Segment& seg) override {
        if (!world_) return "";
        auto w = seg.writer("world");
        if (!w) return w.error();
        world_tm_ = std::move(w).value();
        world_->attach_telemetry(&world_tm_);
        return "";
    }
    void flush_logs() noexcept override { app_->flush_log(); }

    // Hold, then idle; with the world, its step still runs before each shutdown tick.
    void shutdown(const rt::RtPlan& plan) noexcept override {
        app_->shutdown(plan, world_ ? world_->device_loop() : nullptr);
    }
    void print_summary(std::FILE* out) const override {
        app_->control().print_summary(out);
        if (world_) world_->print_summary(out);
    }

private:
    ipc::ChannelWriter world_tm_;
};

}  // namespace

std::unique_ptr<BoxApp> make_slave_box(const config::TeleopConfig& cfg, std::string* error, int* exit_code) {
    *exit_code = kLink;  // what building fails on is the key or the socket; devices come in start()
    auto b = std::make_unique<SlaveBox>();
    if (!b->build(cfg, error, exit_code)) return nullptr;
    return b;
}

}  // namespace teleop::teleopd
