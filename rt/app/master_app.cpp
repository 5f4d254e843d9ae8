#include "rt/app/master_app.hpp"

#include "drivers/usb/libusb_device.hpp"
#include "rt/app/loop_names.hpp"

namespace teleop::app {

MasterApp::~MasterApp() = default;

std::unique_ptr<MasterApp> MasterApp::create(const config::TeleopConfig& cfg, MasterOptions opt,
                                             std::string* error) {
    if (cfg.role != config::Role::kMaster) {
        *error = cfg.source + ": role is not \"master\"";
        return nullptr;
    }
    const bool scripted = cfg.emulation.op != config::Operator::kNone;
    if (scripted && !cfg.falcon.emulated) {
        *error = cfg.source + ": emulation.operator (the scripted operator) needs devices.falcon = \"emulated\"";
        return nullptr;
    }
    std::unique_ptr<MasterApp> app(new MasterApp());
    app->cfg_ = cfg;

    falcon::FalconConfig fc;
    fc.loader.firmware_path = cfg.falcon_firmware;
    fc.force_limit_n = cfg.control.force.falcon_force_limit_n;  // the config may only lower the ceiling
    app->opener_ = opt.opener;
    if (app->opener_ == nullptr) {
        usb::LibusbSelector sel;
        sel.index = cfg.falcon.usb_index;
        app->own_opener_ = std::make_unique<usb::LibusbOpener>(sel);
        app->opener_ = app->own_opener_.get();
    }
    if (const std::string e = falcon::validate(fc); !e.empty()) {
        *error = e;
        return nullptr;
    }
    app->driver_ = std::make_unique<falcon::FalconDriver>(*app->opener_, fc);

    if (!make_link(cfg, opt.datagram, opt.nonce_seed, &app->link_, error)) return nullptr;

    MasterControlConfig mc;
    mc.control = at_tick_rate(cfg.control, cfg.rt);
    mc.variable_mapping = cfg.mapping == config::Mapping::kVariable;
    DeviceClock& clock = opt.clock != nullptr ? *opt.clock : app->loop_time_;
    app->falcon_io_ = std::make_unique<FalconIo>(*app->driver_, clock, app->grip_, app->force_);
    app->control_ = std::make_unique<MasterControl>(mc, *app->link_.endpoint, app->grip_, app->force_, app->view_);
    app->commands_ = std::make_unique<MasterCommands>(*app->control_, cfg.control.mapping);
    app->commanded_ = std::make_unique<CommandedLoop>(*app->control_, *app->commands_, app->inbox_);
    return app;
}

std::string MasterApp::start() { return driver_->start(); }

std::vector<rt::StepLoop> MasterApp::loops() {
    const config::RtSettings& r = cfg_.rt;
    return {
        box_loop(falcon_io_.get(), kMasterLoops[0], r, r.io),
        box_loop(commanded_.get(), kMasterLoops[1], r, r.link, control_phase(r)),
    };
}

void MasterApp::shutdown() noexcept { driver_->stop(); }

}  // namespace teleop::app
