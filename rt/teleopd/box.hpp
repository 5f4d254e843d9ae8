// One teleopd box at run time: the application (master or slave, behind BoxApp) built from the
// config, its telemetry segment and command ring, and the hooks main() needs to run it on the
// real-time runner without knowing which role it is.
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "ipc/command_ring.hpp"
#include "ipc/telemetry_writer.hpp"
#include "rt/config/config.hpp"
#include "rt/loop_config.hpp"
#include "rt/teleopd/box_app.hpp"

namespace teleop::teleopd {

// The telemetry segment's name: telemetry.name, or the role when it is empty.
std::string telemetry_name(const config::TeleopConfig& cfg);

class Box {
public:
    // Start-up: builds the app, starts its devices, creates the telemetry segment. On failure
    // *exit_code is one of exit_codes.hpp and *error says what to fix.
    static std::unique_ptr<Box> create(const config::TeleopConfig& cfg, std::string* error, int* exit_code);

    std::vector<rt::StepLoop> loops() { return app_->loops(); }
    void trip() noexcept { app_->trip(); }
    void request_precontact() noexcept { app_->request_precontact(); }
    // Polled by the chores loop (relaxed atomics only).
    bool script_done() const noexcept { return app_->script_done(); }
    bool device_fault() const noexcept { return app_->device_fault(); }
    // A "stop" came in on the command channel: stop as on SIGTERM.
    bool stop_requested() const noexcept { return app_->stop_requested(); }
    const link::Endpoint& link() const noexcept { return app_->link(); }
    ipc::ChannelWriter& loops_channel() noexcept { return loops_tm_; }
    ipc::ChannelWriter& latency_channel() noexcept { return latency_tm_; }
    // Another process truncated the segment under us (the SIGBUS guard caught it): stop safely.
    bool telemetry_truncated() const noexcept { return segment_ && segment_->truncated(); }
    // After the loops stopped.
    void shutdown(const rt::RtPlan& plan) noexcept { app_->shutdown(plan); }
    void print_summary(std::FILE* out) const;
    // Master with the scripted operator: one CSV row per trial.
    bool write_results(const std::string& path, std::string* error) const { return app_->write_results(path, error); }
    std::string flush_logs(rt::Nanos now) { return app_->flush_logs(now); }

private:
    std::unique_ptr<ipc::Segment> segment_;
    std::unique_ptr<ipc::CommandRing> commands_;  // the experimenter's, beside the segment
    ipc::ChannelWriter control_tm_, link_tm_, loops_tm_, latency_tm_, command_tm_;
    std::unique_ptr<BoxApp> app_;  // last: it points at the writers and the ring, so it goes first
};

}  // namespace teleop::teleopd
