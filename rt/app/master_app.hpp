// The master box: Novint Falcon (real on USB, or emulated with a scripted operator holding the
// grip), the link to the slave, and two loops: Falcon I/O (1 kHz) and control + link (1 kHz).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "drivers/falcon/falcon_driver.hpp"
#include "drivers/usb/device.hpp"
#include "ipc/command_drain.hpp"
#include "rt/app/box_commands.hpp"
#include "rt/app/demo_operator.hpp"
#include "rt/app/falcon_io.hpp"
#include "rt/app/link_setup.hpp"
#include "rt/app/box_loops.hpp"
#include "rt/app/master_control.hpp"
#include "rt/config/config.hpp"

namespace teleop::app {

struct MasterOptions {
    link::Datagram* datagram = nullptr;  // nullptr: the config's UDP socket
    std::uint64_t nonce_seed = 0;        // 0: system RNG
    DemoOperatorConfig demo;             // the scripted operator's manner (emulation.operator = "exp2")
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
    void attach_commands(ipc::CommandRing& ring, ipc::ChannelWriter* acks);
    bool stop_requested() const noexcept { return commands_ && commands_->stop_requested(); }
    // After the loops stopped: zero force on the Falcon, close it.
    void shutdown() noexcept;

    MasterControl& control() noexcept { return *control_; }
    const MasterControl& control() const noexcept { return *control_; }
    const FalconIo& falcon_io() const noexcept { return *falcon_io_; }
    const falcon::FalconDriver& falcon() const noexcept { return *driver_; }
    const link::Endpoint& link() const noexcept { return *link_.endpoint; }
    const DemoOperator* demo() const noexcept { return operator_.get(); }
    const EmulatedFalcon* emulated() const noexcept { return emulated_.get(); }

private:
    MasterApp() = default;

    config::TeleopConfig cfg_;
    std::unique_ptr<EmulatedFalcon> emulated_;
    std::unique_ptr<usb::Opener> opener_;
    std::unique_ptr<falcon::FalconDriver> driver_;
    LinkParts link_;
    GripRing grip_;
    ForceRing force_;
    OperatorRing operator_ring_;
    std::unique_ptr<DemoOperator> operator_;
    std::unique_ptr<FalconIo> falcon_io_;
    std::unique_ptr<MasterControl> control_;
    std::unique_ptr<MasterCommands> commands_;
    std::unique_ptr<ipc::CommandedStep> commanded_control_;
};

}  // namespace teleop::app
