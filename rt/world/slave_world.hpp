// The slave box's emulated world (issue 10 §1): the emulated hand on its own time line and the
// experimenter who puts the objects in it. It exists only when the config says devices.hand =
// "emulated"; the product gets a CAN bus, a device clock and an object placer from it and never
// learns whether there is a world behind them.
//
// The experimenter watches what anyone in the lab sees: the slave's published view (a new
// pre-contact started) and the hand itself (the fingers opened). A pre-contact that follows an
// opening is a new object: the next of the trial list, or the one an "object NAME" command chose;
// one without an opening is a retry on the same object.
#pragma once

#include <atomic>
#include <cstdio>
#include <memory>
#include <string>

#include "ipc/telemetry_writer.hpp"
#include "rt/app/device_clock.hpp"
#include "rt/app/slave_app.hpp"
#include "rt/config/config.hpp"
#include "rt/world/chain.hpp"
#include "rt/world/emulated_hand.hpp"

namespace teleop::world {

class SlaveWorld final : public rt::Step, public app::DeviceClock {
public:
    // Start-up: the objects file and the trial list of the config; nullptr with *error naming the
    // file and the key when they are wrong.
    static std::unique_ptr<SlaveWorld> create(const config::TeleopConfig& cfg, std::string* error);

    // What the product is built with (app::SlaveOptions).
    app::SlaveOptions options() noexcept;
    // Start-up, after the product is built: the view the world watches.
    void attach(app::SlaveApp& app) noexcept { view_ = &app.published_view(); }
    void attach_telemetry(ipc::ChannelWriter* world) noexcept { tm_ = world; }
    // The box's loops with the world first in its device loop.
    std::vector<rt::StepLoop> loops(std::vector<rt::StepLoop> product) { return chain_.wrap(*this, std::move(product)); }
    rt::Step* device_loop() noexcept { return chain_.device_loop(); }

    void step(rt::Nanos now) noexcept override;
    rt::Nanos device_time(rt::Nanos loop_now) noexcept override { return hand_.bus_time(loop_now); }

    const EmulatedHand& hand() const noexcept { return hand_; }
    EmulatedHand& hand() noexcept { return hand_; }
    std::uint32_t placed() const noexcept { return placed_.load(std::memory_order_relaxed); }
    void print_summary(std::FILE* out) const;

private:
    SlaveWorld(const hand_emu::HandEmuConfig& cfg, hand_emu::ObjectTable objects, std::vector<std::uint32_t> trials)
        : hand_(cfg, std::move(objects), std::move(trials)) {}
    void experimenter() noexcept;
    void publish(rt::Nanos now) noexcept;

    EmulatedHand hand_;
    Chain chain_;
    app::SlaveViewRing* view_ = nullptr;
    app::SlaveView seen_{};
    std::uint32_t precontacts_ = 0;  // the last pre-contact count seen
    bool opened_ = true;             // the fingers were open since the last placement
    std::atomic<std::uint32_t> placed_{0};
    // Open enough to take an object out: below every object's contact angle (docs/objects.md).
    static constexpr double kOpenAngle = 0.40;
    ipc::ChannelWriter* tm_ = nullptr;
};

}  // namespace teleop::world
