// The slave box: the BarrettHand on SocketCAN (or whatever bus the options give: the emulated
// world's, rt/world/), the link to the master, and three loops: hand I/O (1 kHz), control + link (1 kHz), estimator (1 kHz feed,
// 10 ms RLS step). Built from the config at start-up; nothing in the loops allocates.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "drivers/barrett/hand.hpp"
#include "drivers/can/bus.hpp"
#include "ipc/command_drain.hpp"
#include "rt/app/box_commands.hpp"
#include "rt/app/command_inbox.hpp"
#include "rt/app/device_clock.hpp"
#include "rt/app/estimator_loop.hpp"
#include "rt/app/hand_io.hpp"
#include "rt/app/link_setup.hpp"
#include "rt/app/box_loops.hpp"
#include "rt/app/slave_control.hpp"
#include "rt/config/config.hpp"
#include "rt/process.hpp"

namespace teleop::app {

struct SlaveOptions {
    link::Datagram* datagram = nullptr;       // nullptr: the UDP socket of the config's link section
    std::uint64_t nonce_seed = 0;             // 0: nonces from the system RNG; else deterministic
    can::Bus* bus = nullptr;                  // nullptr: SocketCAN, the config's devices.can_interface
    DeviceClock* clock = nullptr;             // the device's time; nullptr: loop time
    ObjectWorld* objects = nullptr;           // who takes "object NAME" commands; nullptr: refused
};

class SlaveApp {
public:
    // Start-up: opens the CAN bus (or builds the emulated hand), reads the key, opens the socket.
    static std::unique_ptr<SlaveApp> create(const config::TeleopConfig& cfg, SlaveOptions opt, std::string* error);
    ~SlaveApp();

    std::string start();  // the hand's start-up sequence (blocking); "" or what failed
    std::vector<rt::StepLoop> loops();
    // Start-up, before loops(): the hand-io loop (where an object placer runs) takes the
    // experimenter's commands off `ring` before each tick and acknowledges them on `acks`.
    void attach_commands(ipc::CommandRing& ring, ipc::ChannelWriter* acks) { commanded_io_->attach(ring, acks); }
    bool stop_requested() const noexcept { return commands_->stop_requested(); }
    // The view the control loop publishes every tick (one reader).
    SlaveViewRing& published_view() noexcept { return view_; }
    // After the loops stopped: fingers hold, then idle (the worm drives keep them where they are).
    // Runs the hold-then-idle sequence on a PeriodicRunner of its own under `plan` (the hand-io
    // loop's settings); device_loop: the step that ran loops()[0] (nullptr: the hand I/O itself).
    void shutdown(const rt::RtPlan& plan, rt::Step* device_loop = nullptr) noexcept;

    SlaveControl& control() noexcept { return *control_; }
    const SlaveControl& control() const noexcept { return *control_; }
    // Writes buffered CAN log lines (the ring is SPSC: one thread, outside the loops' hot path).
    void flush_log() noexcept { hand_->flush_log(); }
    const EstimatorLoop& estimator() const noexcept { return *estimator_; }
    const HandIo& hand_io() const noexcept { return *hand_io_; }
    const barrett::Hand& hand() const noexcept { return *hand_; }
    const link::Endpoint& link() const noexcept { return *link_.endpoint; }

private:
    SlaveApp() = default;

    config::TeleopConfig cfg_;
    std::unique_ptr<can::Bus> can_;  // SocketCAN on the rig
    LoopTime loop_time_;
    std::unique_ptr<barrett::Hand> hand_;
    LinkParts link_;
    HandSampleRing hand_samples_;
    HandSetpointRing setpoints_;
    EstimatorSampleRing estimator_samples_;
    StiffnessRing stiffness_;
    SlaveViewRing view_;
    CommandInbox inbox_;  // nothing in-process commands the slave today
    std::unique_ptr<HandIo> hand_io_;
    std::unique_ptr<SlaveControl> control_;
    std::unique_ptr<EstimatorLoop> estimator_;
    std::unique_ptr<SlaveCommands> commands_;
    std::unique_ptr<CommandedLoop> commanded_io_;
};

}  // namespace teleop::app
