#include "rt/app/slave_app.hpp"

#include <ctime>

#include "drivers/can/socketcan.hpp"
#include "rt/clocks.hpp"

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
    scc.control = cfg.control;
    scc.finger_lever_m = cfg.finger_lever_m;
    DeviceClock& clock = opt.clock != nullptr ? *opt.clock : app->loop_time_;
    app->hand_io_ = std::make_unique<HandIo>(*app->hand_, clock, app->hand_samples_, app->setpoints_);
    app->control_ = std::make_unique<SlaveControl>(scc, *app->link_.endpoint, app->hand_samples_, app->setpoints_,
                                                   app->estimator_samples_, app->stiffness_, app->view_);
    app->estimator_ = std::make_unique<EstimatorLoop>(cfg.control, app->estimator_samples_, app->stiffness_);
    app->commands_ = std::make_unique<SlaveCommands>(opt.objects);
    app->commanded_io_ = std::make_unique<CommandedLoop>(*app->hand_io_, *app->commands_, app->inbox_);
    return app;
}

std::string SlaveApp::start() { return hand_->start(); }

std::vector<LoopSpec> SlaveApp::loops() {
    const config::RtSettings& r = cfg_.rt;
    return {
        {commanded_io_.get(), "hand-io", rt::kMillisecond, r.io.priority, r.io.cpu},
        {control_.get(), "slave-link", rt::kMillisecond, r.link.priority, r.link.cpu},
        {estimator_.get(), "estimator", rt::kMillisecond, r.estimator.priority, r.estimator.cpu},
    };
}

void SlaveApp::shutdown(rt::Nanos t0, bool real_time, rt::Step* device_loop) noexcept {
    rt::Step& io = device_loop != nullptr ? *device_loop : static_cast<rt::Step&>(*hand_io_);
    // The loops have stopped: this thread owns the hand now. Hold for 50 ms, then idle.
    rt::Nanos t = t0;
    auto run = [&](HandAction a, int ticks) {
        for (int i = 0; i < ticks; ++i) {
            HandSample drop;
            while (hand_samples_.try_pop(drop)) {}
            HandSetpoint sp;
            sp.action = a;
            setpoints_.try_push(sp);
            t += rt::kMillisecond;
            if (real_time) {
                const timespec ts = rt::to_timespec(t);
                clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
            }
            io.step(t);
        }
    };
    run(HandAction::kHold, 50);
    run(HandAction::kIdle, 10);
    hand_->flush_log();
}

}  // namespace teleop::app
