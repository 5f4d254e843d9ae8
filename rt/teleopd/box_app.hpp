// What a teleopd Box needs from its application, whichever the role: the master's or the slave's
// app with its emulated world (when the config's devices are emulated), behind one small
// interface, so the Box is written once and the role is chosen only where it is built.
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "ipc/command_ring.hpp"
#include "ipc/link/endpoint.hpp"
#include "ipc/telemetry_writer.hpp"
#include "rt/config/config.hpp"
#include "rt/loop_config.hpp"
#include "rt/process.hpp"

namespace teleop::teleopd {

class BoxApp {
public:
    virtual ~BoxApp() = default;

    // Start-up, in this order, all before the loops run.
    virtual std::string start() = 0;                 // the devices; "" or what failed
    virtual ipc::Schema schema() const = 0;          // its control, link and loops channels
    virtual void add_world_channel(ipc::Schema&) const {}  // after the command channel, as before
    virtual const char* control_channel() const = 0;  // the name of the control channel in that schema
    virtual void attach_telemetry(ipc::ChannelWriter* control, ipc::ChannelWriter* link) noexcept = 0;
    virtual std::string attach_world_telemetry(ipc::Segment&) { return ""; }  // "" or why not
    virtual void attach_commands(ipc::CommandRing& ring, ipc::ChannelWriter* acks) = 0;

    // With an emulated world, the world runs first in the device loop (rt/world/chain.hpp).
    virtual std::vector<rt::StepLoop> loops() = 0;
    // Polled from the chores loop (relaxed atomics only).
    virtual void trip() noexcept = 0;
    virtual bool device_fault() const noexcept = 0;
    virtual bool stop_requested() const noexcept = 0;
    virtual bool script_done() const noexcept { return false; }
    virtual void request_precontact() noexcept {}
    // Flushes the box's logs (the slave's CAN log); returns a journal line when frames were lost
    // since the last one (at most one in 10 s), else "".
    virtual std::string flush_logs(rt::Nanos /*now*/) { return ""; }
    virtual const link::Endpoint& link() const noexcept = 0;

    // After the loops stopped.
    virtual void shutdown(const rt::RtPlan& plan) noexcept = 0;
    virtual void print_summary(std::FILE* out) const = 0;  // the role's lines; the Box adds the link's
    virtual bool write_results(const std::string& /*path*/, std::string* /*error*/) const { return true; }
};

// Build the role's app (and its world). On failure nullptr, *error says what to fix and
// *exit_code is one of exit_codes.hpp.
std::unique_ptr<BoxApp> make_master_box(const config::TeleopConfig& cfg, std::string* error, int* exit_code);
std::unique_ptr<BoxApp> make_slave_box(const config::TeleopConfig& cfg, std::string* error, int* exit_code);

}  // namespace teleop::teleopd
