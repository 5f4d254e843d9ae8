#include "rt/app/master_app.hpp"

#include "drivers/usb/emulated_device.hpp"
#include "drivers/usb/libusb_device.hpp"

namespace teleop::app {

MasterApp::~MasterApp() = default;

std::unique_ptr<MasterApp> MasterApp::create(const config::TeleopConfig& cfg, MasterOptions opt,
                                             std::string* error) {
    if (cfg.role != config::Role::kMaster) {
        *error = cfg.source + ": role is not \"master\"";
        return nullptr;
    }
    const bool scripted = cfg.emulation.op == config::Operator::kExp2;
    if (scripted && !cfg.falcon.emulated) {
        *error = cfg.source + ": emulation.operator = \"exp2\" needs devices.falcon = \"emulated\"";
        return nullptr;
    }
    std::unique_ptr<MasterApp> app(new MasterApp());
    app->cfg_ = cfg;

    falcon::FalconConfig fc;
    fc.loader.firmware_path = cfg.falcon_firmware;
    fc.force_limit_n = cfg.control.force.falcon_force_limit_n;  // the config may only lower the ceiling
    if (cfg.falcon.emulated) {
        falcon_emu::EmulatorConfig ec;
        ec.seed = cfg.emulation.seed;
        ec.firmware_loaded = true;  // the project ships no firmware: the emulated DSP already runs it
        app->emulated_ = std::make_unique<EmulatedFalcon>(ec);
        app->opener_ = std::make_unique<usb::EmulatedOpener>(app->emulated_->device);
    } else {
        usb::LibusbSelector sel;
        sel.index = cfg.falcon.usb_index;
        app->opener_ = std::make_unique<usb::LibusbOpener>(sel);
    }
    if (const std::string e = falcon::validate(fc); !e.empty()) {
        *error = e;
        return nullptr;
    }
    app->driver_ = std::make_unique<falcon::FalconDriver>(*app->opener_, fc);

    if (!make_link(cfg, opt.datagram, opt.nonce_seed, &app->link_, error)) return nullptr;

    MasterControlConfig mc;
    mc.control = at_tick_rate(cfg.control);
    mc.variable_mapping = cfg.mapping == config::Mapping::kVariable;
    opt.demo.button_of = mc.button_of;
    opt.demo.trials = cfg.emulation.trials;
    OperatorRing* op_ring = nullptr;
    if (scripted) {
        app->operator_ = std::make_unique<DemoOperator>(opt.demo);
        op_ring = &app->operator_ring_;
    }
    app->falcon_io_ = std::make_unique<FalconIo>(*app->driver_, app->emulated_.get(), app->grip_, app->force_, op_ring);
    app->control_ = std::make_unique<MasterControl>(mc, *app->link_.endpoint, app->grip_, app->force_,
                                                    app->operator_.get(), op_ring);
    return app;
}

std::string MasterApp::start() { return driver_->start(); }

void MasterApp::attach_commands(ipc::CommandRing& ring, ipc::ChannelWriter* acks) {
    commands_ = std::make_unique<MasterCommands>(*control_, cfg_.control.mapping);
    commanded_control_ = std::make_unique<ipc::CommandedStep>(*control_, ring, *commands_, acks);
}

std::vector<rt::StepLoop> MasterApp::loops() {
    const config::RtSettings& r = cfg_.rt;
    rt::Step* control = commanded_control_ ? static_cast<rt::Step*>(commanded_control_.get()) : control_.get();
    return {
        box_loop(falcon_io_.get(), "falcon-io", r.io),
        box_loop(control, "master-link", r.link),
    };
}

void MasterApp::shutdown() noexcept { driver_->stop(); }

}  // namespace teleop::app
