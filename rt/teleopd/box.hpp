// One teleopd box at run time: the application (master or slave) built from the config, its
// telemetry segment, and the hooks main() needs to run it on the real-time runner without
// knowing which role it is.
#pragma once

#include <atomic>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "ipc/command_ring.hpp"
#include "ipc/telemetry_writer.hpp"
#include "rt/loop_config.hpp"
#include "rt/app/master_app.hpp"
#include "rt/app/slave_app.hpp"
#include "rt/config/config.hpp"
#include "rt/world/master_world.hpp"
#include "rt/world/slave_world.hpp"

namespace teleop::teleopd {

// The telemetry segment's name: telemetry.name, or the role when it is empty.
std::string telemetry_name(const config::TeleopConfig& cfg);

class Box {
public:
    // Start-up: builds the app, starts its devices, creates the telemetry segment. On failure
    // *exit_code is one of exit_codes.hpp and *error says what to fix.
    static std::unique_ptr<Box> create(const config::TeleopConfig& cfg, std::string* error, int* exit_code);

    // With an emulated world, the world runs first in the device loop (rt/world/chain.hpp).
    std::vector<rt::StepLoop> loops();
    void trip() noexcept;
    void request_precontact() noexcept { if (master_) master_->request_precontact(); }
    // Polled by the main thread (relaxed atomics only).
    bool script_done() const noexcept;
    bool device_fault() const noexcept;
    // A "stop" came in on the command channel: stop as on SIGTERM.
    bool stop_requested() const noexcept { return master_ ? master_->stop_requested() : slave_->stop_requested(); }
    const link::Endpoint& link() const noexcept { return master_ ? master_->link() : slave_->link(); }
    ipc::ChannelWriter& loops_channel() noexcept { return loops_tm_; }
    // Another process truncated the segment under us (the SIGBUS guard caught it): stop safely.
    bool telemetry_truncated() const noexcept { return segment_ && segment_->truncated(); }
    // After the loops stopped.
    void shutdown(const rt::RtPlan& plan) noexcept;
    void print_summary(std::FILE* out) const;
    // Master with the scripted operator: one CSV row per trial.
    bool write_results(const std::string& path, std::string* error) const;
    void flush_logs() noexcept;

private:
    config::TeleopConfig cfg_;
    // The emulated world, built first when the config's devices are emulated; none on the rig.
    std::unique_ptr<world::MasterWorld> master_world_;
    std::unique_ptr<world::SlaveWorld> slave_world_;
    std::unique_ptr<app::MasterApp> master_;
    std::unique_ptr<app::SlaveApp> slave_;
    std::unique_ptr<ipc::Segment> segment_;
    std::unique_ptr<ipc::CommandRing> commands_;  // the experimenter's, beside the segment
    ipc::ChannelWriter control_tm_, link_tm_, loops_tm_, command_tm_, world_tm_;
};

}  // namespace teleop::teleopd
