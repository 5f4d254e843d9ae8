// The slave box's emulated world (issue 10 §1): the emulated hand on its own time line and the
// experimenter who puts the objects in it. It exists only when the config says devices.hand =
// "emulated"; the product gets a CAN bus, a device clock and an object placer from it and never
// learns whether there is a world behind them.
//
// The experimenter watches what anyone in the lab sees: the slave's published view (a pre-contact
// running) and the hand itself. When the hand has opened after touching the object (or at start),
// the next object goes in, whatever the condition (variable with a pre-contact, constant without):
// the next of the trial list, or the one an "object NAME" command chose. A pre-contact retried
// without opening the hand stays on the same object.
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
    // The box's loops with the world first in its device loop, and the emulated bus run up to the
    // time of hand-io's set-point release before it sends (docs/can-schedule.md).
    std::vector<rt::StepLoop> loops(std::vector<rt::StepLoop> product) {
        return chain_.wrap(*this, std::move(product), &bus_to_now_);
    }
    rt::Step* device_loop() noexcept { return chain_.device_loop(); }
    // What loops() runs before hand-io's set-point release: the bus up to its time (for a caller
    // that assembles the device loop itself, bench-link's timed copy).
    rt::Step* before_setpoints() noexcept { return &bus_to_now_; }

    void step(rt::Nanos now) noexcept override;
    rt::Nanos device_time(rt::Nanos loop_now) noexcept override { return hand_.bus_time(loop_now); }

    const EmulatedHand& hand() const noexcept { return hand_; }
    EmulatedHand& hand() noexcept { return hand_; }
    // Objects put in the hand so far (taking the last one out, past the list, is not counted).
    std::uint32_t placed() const noexcept { return placed_.load(std::memory_order_relaxed); }
    void print_summary(std::FILE* out) const;
    // The experimenter of a procedure that picks each object as it goes (teleop-experiment's
    // session rig, Exp. 1's staircase and Exp. 2's trials on one rig), between two trials: the
    // next time the hand is open (at once if it is), the object in it is replaced by `name`
    // instead of the trial list's next, and the list's swap waits for a new touch. The operator
    // ends a trial on the angles it sees (DemoOperatorConfig::swap_angle), which lag the hand's,
    // so a finger may still rest on a large object then: hence "the next time open". Between
    // steps only (the rig's thread). False for a name the objects file does not have.
    bool swap_object(const char* name) noexcept;

private:
    SlaveWorld(const hand_emu::HandEmuConfig& cfg, hand_emu::ObjectTable objects, std::vector<std::uint32_t> trials)
        : hand_(cfg, std::move(objects), std::move(trials)) {}
    void experimenter() noexcept;
    void publish(rt::Nanos now) noexcept;

    struct BusToNow final : rt::Step {
        explicit BusToNow(SlaveWorld& w) noexcept : world(w) {}
        void step(rt::Nanos now) noexcept override { world.hand_.advance(world.device_time(now)); }
        SlaveWorld& world;
    };

    EmulatedHand hand_;
    BusToNow bus_to_now_{*this};
    Chain chain_;
    app::SlaveViewRing* view_ = nullptr;
    app::SlaveView seen_{};
    std::uint32_t serial_ = 0;       // placements so far (EmulatedHand::place's serial)
    bool touched_ = false;           // a finger touched the object since it was placed
    std::uint32_t swap_ = 0;         // swap_object's object id, until the hand is open
    std::atomic<std::uint32_t> placed_{0};
    // Open enough to take an object out: well below every object's contact angle (0.45 rad and
    // up, docs/objects.md), and below where a pre-contact's release leaves the fingers (about
    // 0.4 rad on the plush doll), so the release is never taken for the end of a trial.
    static constexpr double kOpenAngle = 0.25;
    static constexpr double kTouchTorque = 0.005;  // N*m, 0.1 N at the 5 cm lever: a real touch
    ipc::ChannelWriter* tm_ = nullptr;
};

}  // namespace teleop::world
