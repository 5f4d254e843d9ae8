#include "rt/app/slave_app.hpp"

#include <cstdio>

#include "drivers/can/socketcan.hpp"
#include "rt/app/loop_names.hpp"
#include "rt/periodic_runner.hpp"

namespace teleop::app {

SlaveApp::~SlaveApp() = default;

std::unique_ptr<SlaveApp> SlaveApp::create(const config::TeleopConfig& cfg, SlaveOptions opt,
                                           std::string* error) {
    if (cfg.role != config::Role::kSlave) {
        *error = cfg.source + ": role is not \"slave\"";
        return nullptr;
    }
    std::unique_ptr<SlaveApp> app(new SlaveApp());
    app->cfg_ = cfg;

    barrett::HandConfig hc;
    hc.can_log_path = cfg.can_log_file;
    if (!cfg.hand.emulated) hc.can_log_interface = cfg.hand.can_interface;  // emulated: candump's usual can0
    hc.probe_timeout = static_cast<rt::Nanos>(cfg.hand_probe_timeout_ms) * rt::kMillisecond;
    hc.can_log_max_bytes = static_cast<std::uint64_t>(cfg.can_log_max_mb) << 20;
    can::Bus* bus = opt.bus;
    if (bus == nullptr) {
        auto sc = can::SocketCanBus::open(cfg.hand.can_interface, error);
        if (!sc) return nullptr;
        bus = sc.get();
        app->can_ = std::move(sc);
    }
    app->hand_ = std::make_unique<barrett::Hand>(*bus, hc);

    if (!make_link(cfg, opt.datagram, opt.nonce_seed, &app->link_, error)) return nullptr;

    SlaveControlConfig scc;
    scc.control = at_tick_rate(cfg.control, cfg.rt);
    scc.finger_lever_m = cfg.finger_lever_m;
    DeviceClock& clock = opt.clock != nullptr ? *opt.clock : app->loop_time_;
    app->hand_io_ = std::make_unique<HandIo>(*app->hand_, clock, app->hand_samples_, app->setpoints_);
    app->control_ = std::make_unique<SlaveControl>(scc, *app->link_.endpoint, app->hand_samples_, app->setpoints_,
                                                   app->estimator_samples_, app->stiffness_, app->view_);
    app->estimator_ = std::make_unique<EstimatorLoop>(scc.control, app->estimator_samples_, app->stiffness_);
    app->commands_ = std::make_unique<SlaveCommands>(opt.objects);
    app->commanded_io_ = std::make_unique<CommandedLoop>(*app->hand_io_, *app->commands_, app->inbox_);
    return app;
}

std::string SlaveApp::start() { return hand_->start(); }

std::vector<rt::StepLoop> SlaveApp::loops() {
    const config::RtSettings& r = cfg_.rt;
    rt::StepLoop io = box_loop(commanded_io_.get(), kSlaveLoops[0], r, r.io);
    io.config.after = &hand_io_->setpoints();  // this tick's set-points, after slave control
    io.config.after_offset = setpoint_offset(r);
    return {
        io,
        box_loop(control_.get(), kSlaveLoops[1], r, r.link, control_phase(r)),
        box_loop(estimator_.get(), kSlaveLoops[2], r, r.estimator, control_phase(r)),
    };
}

namespace {

// After the loops stopped: one device-loop tick per release, the fingers held for the first 50,
// then idle. Everything the control loop would have sent is dropped.
class HoldThenIdle final : public rt::Step {
public:
    static constexpr int kHoldTicks = 50, kIdleTicks = 10;
    HoldThenIdle(rt::Step& io, rt::Step& send, HandSampleRing& samples, HandSetpointRing& setpoints)
        : io_(io), send_(send), samples_(samples), setpoints_(setpoints) {}
    void step(rt::Nanos now) noexcept override {
        HandSample drop;
        while (samples_.try_pop(drop)) {}
        HandSetpoint sp;
        sp.action = ticks_++ < kHoldTicks ? HandAction::kHold : HandAction::kIdle;
        setpoints_.try_push(sp);
        io_.step(now);
        send_.step(now);  // the tick's set-point slots, at once: no control loop runs now
    }

private:
    rt::Step& io_;
    rt::Step& send_;
    HandSampleRing& samples_;
    HandSetpointRing& setpoints_;
    int ticks_ = 0;
};

}  // namespace

void SlaveApp::shutdown(const rt::RtPlan& plan, rt::Step* device_loop) noexcept {
    // The loops have stopped: a runner of its own now owns the hand, on the hand-io loop's settings
    // (with an emulated world, the world's chain runs in that loop: rt/world/chain.hpp).
    rt::Step& io = device_loop != nullptr ? *device_loop : static_cast<rt::Step&>(*hand_io_);
    HoldThenIdle seq(io, hand_io_->setpoints(), hand_samples_, setpoints_);
    rt::StepLoop l = box_loop(&seq, "hand-shutdown", cfg_.rt, cfg_.rt.io);
    l.config.max_ticks = HoldThenIdle::kHoldTicks + HoldThenIdle::kIdleTicks;
    rt::PeriodicRunner runner(plan);
    runner.add(*l.step, l.config);
    if (const std::string e = runner.start(); !e.empty()) {
        std::fprintf(stderr, "teleopd: shutdown: %s; the fingers stay where the last set-point left them\n", e.c_str());
    } else {
        runner.join();
    }
    hand_->flush_log();
}

}  // namespace teleop::app
