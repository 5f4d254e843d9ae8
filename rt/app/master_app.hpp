// The master box: the Novint Falcon on USB (or whatever device the options give: the emulated
// world's, rt/world/), the link to the slave, and two loops: Falcon I/O (1 kHz) and control + link
// (1 kHz), which takes the experimenter's commands before each tick.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "drivers/falcon/falcon_driver.hpp"
#include "drivers/usb/device.hpp"
#include "ipc/command_drain.hpp"
#include "rt/app/box_commands.hpp"
#include "rt/app/command_inbox.hpp"
#include "rt/app/device_clock.hpp"
#include "rt/app/falcon_io.hpp"
#include "rt/app/link_setup.hpp"
#include "rt/app/box_loops.hpp"
#include "rt/app/master_control.hpp"
#include "rt/config/config.hpp"

namespace teleop::app {

struct MasterOptions {
    link::Datagram* datagram = nullptr;  // nullptr: the config's UDP socket
    std::uint64_t nonce_seed = 0;        // 0: system RNG
    usb::Opener* opener = nullptr;       // nullptr: libusb, the config's devices.falcon_usb_index
    DeviceClock* clock = nullptr;        // the device's time; nullptr: loop time
};

class MasterApp {
public:
    static std::unique_ptr<MasterApp> create(const config::TeleopConfig& cfg, MasterOptions opt, std::string* error);
    ~MasterApp();

    std::string start();  // opens the Falcon, probes / loads its firmware
    std::vector<rt::StepLoop> loops();
    void request_precontact() noexcept { control_->request_precontact(); }
    // Start-up, before loops(): the control loop takes the experimenter's commands off `ring`
    // before each tick and acknowledges them on `acks` (docs/commands.md).
    void attach_commands(ipc::CommandRing& ring, ipc::ChannelWriter* acks) { commanded_->attach(ring, acks); }
    bool stop_requested() const noexcept { return commands_->stop_requested(); }
    // The station's side: the view the control loop publishes every tick (one reader), and the
    // in-process command inbox (one writer), drained like the experimenter's ring.
    MasterViewRing& published_view() noexcept { return view_; }
    CommandInbox& inbox() noexcept { return inbox_; }
    // After the loops stopped: zero force on the Falcon, close it.
    void shutdown() noexcept;

    MasterControl& control() noexcept { return *control_; }
    const MasterControl& control() const noexcept { return *control_; }
    const FalconIo& falcon_io() const noexcept { return *falcon_io_; }
    const falcon::FalconDriver& falcon() const noexcept { return *driver_; }
    const link::Endpoint& link() const noexcept { return *link_.endpoint; }

private:
    MasterApp() = default;

    config::TeleopConfig cfg_;
    std::unique_ptr<usb::Opener> own_opener_;  // the rig's (libusb)
    usb::Opener* opener_ = nullptr;
    LoopTime loop_time_;
    std::unique_ptr<falcon::FalconDriver> driver_;
    LinkParts link_;
    GripRing grip_;
    ForceRing force_;
    MasterViewRing view_;
    CommandInbox inbox_;
    std::unique_ptr<FalconIo> falcon_io_;
    std::unique_ptr<MasterControl> control_;
    std::unique_ptr<MasterCommands> commands_;
    std::unique_ptr<CommandedLoop> commanded_;
};

}  // namespace teleop::app
