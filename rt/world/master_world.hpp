// The master box's emulated world (issue 10 §1): the emulated Falcon on its own time line and,
// with emulation.operator = "exp2", the person holding its grip (the scripted operator of Exp. 2,
// rt/world/demo_operator.hpp). It exists only when devices.falcon = "emulated"; the product gets
// a USB opener and a device clock from it and never learns whether there is a world behind them.
//
// The operator acts only as a person at the station can: the hand on the grip (the emulated
// mechanism), what the station shows (the master's published view), and the station's commands
// (a pre-contact, and the experimenter's mapping and k_p at a trial's start, through the box's
// in-process command inbox: the same handler teleop-ctl reaches).
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include "drivers/falcon_emu/falcon_emulator.hpp"
#include "drivers/usb/emulated_device.hpp"
#include "rt/app/device_clock.hpp"
#include "rt/app/master_app.hpp"
#include "rt/config/config.hpp"
#include "rt/world/chain.hpp"
#include "rt/world/demo_operator.hpp"
#include "rt/world/device_timeline.hpp"

namespace teleop::world {

class MasterWorld final : public rt::Step, public app::DeviceClock {
public:
    // demo: the scripted operator's manner (used with emulation.operator = "exp2").
    static std::unique_ptr<MasterWorld> create(const config::TeleopConfig& cfg, DemoOperatorConfig demo,
                                               std::string* error);

    app::MasterOptions options() noexcept;
    // Start-up, after the product is built: the view the operator watches, the inbox it commands.
    void attach(app::MasterApp& app) noexcept {
        view_ = &app.published_view();
        inbox_ = &app.inbox();
    }
    std::vector<rt::StepLoop> loops(std::vector<rt::StepLoop> product) { return chain_.wrap(*this, std::move(product)); }

    void step(rt::Nanos now) noexcept override;
    rt::Nanos device_time(rt::Nanos loop_now) noexcept override { return timeline_.map(loop_now, device_.now()); }

    const falcon_emu::FalconEmulator& device() const noexcept { return device_; }
    const DemoOperator* demo() const noexcept { return operator_.get(); }
    DemoOperator* demo() noexcept { return operator_.get(); }  // between steps: DemoOperator::set_plan
    // For teleopd's main thread, while the loops run.
    bool script_done() const noexcept { return script_done_.load(std::memory_order_relaxed); }
    std::uint64_t commands_dropped() const noexcept { return commands_dropped_; }
    // A probe's step of the grip (rt/world/haptic_delay.hpp): from the next tick on the
    // operator's hand sits `d` away from where the operator puts it.
    void displace_hand(const falcon::Vec3& d) noexcept { displacement_ = d; }

private:
    explicit MasterWorld(const falcon_emu::EmulatorConfig& cfg) : device_(cfg), opener_(device_) {}
    void operate() noexcept;
    void command(ipc::command::Kind kind, double value) noexcept;  // through the station's inbox

    falcon_emu::FalconEmulator device_;
    usb::EmulatedOpener opener_;
    DeviceTimeline timeline_;
    Chain chain_;
    std::unique_ptr<DemoOperator> operator_;
    app::MasterViewRing* view_ = nullptr;
    app::CommandInbox* inbox_ = nullptr;
    std::uint64_t commands_dropped_ = 0;
    falcon::Vec3 displacement_{0, 0, 0};
    std::atomic<bool> script_done_{false};
};

}  // namespace teleop::world
