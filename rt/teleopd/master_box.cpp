// The master's BoxApp: app::MasterApp, with the emulated Falcon and the scripted operator
// (world::MasterWorld) when `devices.falcon = "emulated"`.
#include <algorithm>
#include <cinttypes>
#include <fstream>

#include "rt/app/master_app.hpp"
#include "rt/app/telemetry.hpp"
#include "rt/teleopd/box_app.hpp"
#include "rt/teleopd/exit_codes.hpp"
#include "rt/world/master_world.hpp"

namespace teleop::teleopd {
namespace {

class MasterBox final : public BoxApp {
public:
    bool build(const config::TeleopConfig& cfg, std::string* error) {
        app::MasterOptions mo;
        if (cfg.falcon.emulated) {
            world_ = world::MasterWorld::create(cfg, {}, error);
            if (!world_) return false;
            mo = world_->options();
        }
        app_ = app::MasterApp::create(cfg, mo, error);
        if (!app_) return false;
        if (world_) world_->attach(*app_);
        return true;
    }

    std::string start() override { return app_->start(); }
    ipc::Schema schema() const override { return app::master_schema(); }
    const char* control_channel() const override { return "master"; }
    void attach_telemetry(ipc::ChannelWriter* control, ipc::ChannelWriter* link) noexcept override {
        app_->control().attach_telemetry(control, link);
    }
    void attach_commands(ipc::CommandRing& ring, ipc::ChannelWriter* acks) override { app_->attach_commands(ring, acks); }

    std::vector<rt::StepLoop> loops() override { return world_ ? world_->loops(app_->loops()) : app_->loops(); }
    void trip() noexcept override { app_->control().trip(); }
    bool device_fault() const noexcept override { return app_->control().device_fault(); }
    bool stop_requested() const noexcept override { return app_->stop_requested(); }
    bool script_done() const noexcept override { return world_ && world_->script_done(); }
    void request_precontact() noexcept override { app_->request_precontact(); }
    const link::Endpoint& link() const noexcept override { return app_->link(); }

    void shutdown(const rt::RtPlan&) noexcept override { app_->shutdown(); }  // zero force, close the Falcon
    void print_summary(std::FILE* out) const override {
        const app::MasterControlCounters& c = app_->control().counters();
        std::fprintf(out, "falcon: max force feedback %.2f N, pre-contacts %" PRIu64 ", k_p changes %" PRIu64 "\n", c.max_f_m,
                     c.precontacts, c.kp_changes);
    }
    bool write_results(const std::string& path, std::string* error) const override;

private:
    std::unique_ptr<world::MasterWorld> world_;  // built first; none on the rig
    std::unique_ptr<app::MasterApp> app_;
};

// With the scripted operator: one CSV row per trial.
bool MasterBox::write_results(const std::string& path, std::string* error) const {
    if (!world_ || world_->demo() == nullptr) return true;
    std::ofstream f(path);
    if (!f) {
        *error = "cannot write " + path;
        return false;
    }
    const world::DemoOperator& op = *world_->demo();
    f << "trial,done,precontact,abort,ks_si,ks_paper,ks_confidence,k_p_deg_per_m,k_m_n_per_m,k_m_product_n_per_m,f_at_d_n,squeezes,fitted,attempts,"
         "max_finger_force_n,max_f_m_n,t_start_s,t_end_s,squeeze_s_mean,condition,kp_plan_deg_per_m\n";
    for (int i = 0; i < op.trials_done(); ++i) {
        const world::TrialResult& r = op.result(i);
        double grasp = 0;
        const int n = std::min(r.squeezes, world::kMaxSqueezes);
        for (int k = 0; k < n; ++k) grasp += r.squeeze_s[static_cast<std::size_t>(k)];
        f << i + 1 << ',' << (r.done ? 1 : 0) << ',' << control::to_string(r.precontact) << ','
          << control::to_string(r.abort) << ',' << r.ks_si << ',' << r.ks_paper << ',' << r.ks_confidence << ','
          << r.k_p / control::kRadPerDeg << ',' << r.k_m << ',' << r.k_m_product << ',' << r.f_at_d << ',' << r.squeezes << ',' << r.fitted << ',' << r.attempts << ',' << r.max_finger_force << ','
          << r.max_f_m << ',' << r.t_start << ',' << r.t_end << ',' << (n ? grasp / n : 0.0) << ','
          << world::to_string(r.plan.condition) << ',' << r.plan.kp_deg_per_m << '\n';
    }
    return static_cast<bool>(f);
}

}  // namespace

std::unique_ptr<BoxApp> make_master_box(const config::TeleopConfig& cfg, std::string* error, int* exit_code) {
    *exit_code = kLink;  // what building fails on is the key or the socket; devices come in start()
    auto b = std::make_unique<MasterBox>();
    if (!b->build(cfg, error)) return nullptr;
    return b;
}

}  // namespace teleop::teleopd
