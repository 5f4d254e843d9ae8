// The slave's BoxApp: app::SlaveApp, with the emulated hand and the experimenter
// (world::SlaveWorld, and its "world" telemetry channel) when `devices.hand = "emulated"`.
#include <cstdint>
#include <cstring>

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
    // The CAN log's losses, loud (docs/faults.md, disk full): the first failed write at once, then
    // frames dropped at most once in 10 s, and at exit (now = INT64_MAX) what is still buffered.
    std::string flush_logs(rt::Nanos now) override {
        app_->flush_log();
        const barrett::HandCounters& c = app_->hand().counters();
        const bool first_error = c.log_write_errno != 0 && !log_error_reported_;
        const bool at_exit = now == INT64_MAX && (c.log_dropped != log_dropped_reported_ || (c.log_write_errno != 0 && c.log_pending_bytes > 0));
        const bool drops_due = c.log_dropped != log_dropped_reported_ && (log_line_at_ == 0 || now - log_line_at_ >= 10 * rt::kSecond);
        if (!first_error && !at_exit && !drops_due) return "";
        std::string l = "CAN log: ";
        if (c.log_write_errno != 0) l += std::string("write failed: ") + std::strerror(c.log_write_errno) + "; ";
        l += std::to_string(c.log_dropped - log_dropped_reported_) + " frames not logged since the last line (" +
             std::to_string(c.log_dropped) + " in total)";
        if (now == INT64_MAX && c.log_write_errno != 0 && c.log_pending_bytes > 0)
            l += ", and the " + std::to_string(c.log_pending_bytes) + " bytes still buffered are lost at exit";
        else
            l += "; the hand runs on";
        log_error_reported_ = log_error_reported_ || c.log_write_errno != 0;
        log_dropped_reported_ = c.log_dropped;
        log_line_at_ = now;
        return l;
    }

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
    std::uint64_t log_dropped_reported_ = 0;
    rt::Nanos log_line_at_ = 0;
    bool log_error_reported_ = false;
};

}  // namespace

std::unique_ptr<BoxApp> make_slave_box(const config::TeleopConfig& cfg, std::string* error, int* exit_code) {
    *exit_code = kLink;  // what building fails on is the key or the socket; devices come in start()
    auto b = std::make_unique<SlaveBox>();
    if (!b->build(cfg, error, exit_code)) return nullptr;
    return b;
}

}  // namespace teleop::teleopd
