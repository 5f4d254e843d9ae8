// The master's BoxApp: app::MasterApp, with the emulated Falcon and the scripted operator
// (world::MasterWorld) when `devices.falcon = "emulated"`.
#include <algorithm>
#include <cinttypes>
#include <fstream>

#include "rt/app/master_app.hpp"
#include "rt/app/telemetry.hpp"
#include "rt/teleopd/role_box.hpp"
#include "rt/teleopd/exit_codes.hpp"
#include "rt/world/master_world.hpp"

namespace teleop::teleopd {
namespace {

class MasterBox final : public RoleBox<app::MasterApp, world::MasterWorld> {
public:
    bool build(const config::TeleopConfig& cfg, std::string* error) {
        return RoleBox::build(cfg, cfg.falcon.emulated, [&] { return world::MasterWorld::create(cfg, {}, error); }, error);
    }

    ipc::Schema schema() const override { return app::master_schema(); }
    const char* control_channel() const override { return "master"; }
    bool script_done() const noexcept override { return world_ && world_->script_done(); }
    void request_precontact() noexcept override { app_->request_precontact(); }

    void shutdown(const rt::RtPlan&) noexcept override { app_->shutdown(); }  // zero force, close the Falcon
    void print_summary(std::FILE* out) const override {
        const app::MasterControlCounters& c = app_->control().counters();
        std::fprintf(out, "falcon: max force feedback %.2f N, pre-contacts %" PRIu64 ", k_p changes %" PRIu64 "\n", c.max_f_m,
                     c.precontacts, c.kp_changes);
    }
    bool write_results(const std::string& path, std::string* error) const override;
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
