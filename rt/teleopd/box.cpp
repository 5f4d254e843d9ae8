#include "rt/teleopd/box.hpp"

#include <cinttypes>
#include <fstream>

#include "drivers/hand_emu/objects.hpp"
#include "ipc/command_drain.hpp"
#include "rt/app/telemetry.hpp"
#include "rt/teleopd/exit_codes.hpp"

namespace teleop::teleopd {
namespace {

bool bind_channels(ipc::Segment& seg, const char* control, ipc::ChannelWriter* c, ipc::ChannelWriter* l,
                   ipc::ChannelWriter* p, std::string* error) {
    auto rc = seg.writer(control);
    auto rl = seg.writer("link");
    auto rp = seg.writer("loops");
    for (auto* r : {&rc, &rl, &rp})
        if (!*r) { *error = r->error(); return false; }
    *c = std::move(rc).value();
    *l = std::move(rl).value();
    *p = std::move(rp).value();
    return true;
}

}  // namespace

std::string telemetry_name(const config::TeleopConfig& cfg) {
    return cfg.telemetry_name.empty() ? config::to_string(cfg.role) : cfg.telemetry_name;
}

std::unique_ptr<Box> Box::create(const config::TeleopConfig& cfg, std::string* error, int* exit_code) {
    std::unique_ptr<Box> b(new Box());
    b->cfg_ = cfg;
    const bool master = cfg.role == config::Role::kMaster;
    *exit_code = kLink;  // what create() fails on is the key or the socket; devices come in start()
    if (master) {
        b->master_ = app::MasterApp::create(cfg, {}, error);
        if (!b->master_) return nullptr;
    } else {
        hand_emu::ObjectTable objects;  // the emulated world's objects file and names are config (exit 2)
        std::vector<std::uint32_t> trials;
        *exit_code = kConfig;
        if (cfg.hand.emulated && !app::load_world_objects(cfg, &objects, &trials, error)) return nullptr;
        *exit_code = kLink;
        b->slave_ = app::SlaveApp::create(cfg, {}, error);
        if (!b->slave_) return nullptr;
    }
    *exit_code = kDevice;
    if (const std::string e = master ? b->master_->start() : b->slave_->start(); !e.empty()) {
        *error = e;
        return nullptr;
    }
    *exit_code = kTelemetry;
    ipc::Schema schema = master ? app::master_schema() : app::slave_schema();
    ipc::add_command_channel(schema);
    auto seg = ipc::Segment::create(telemetry_name(cfg), schema);
    if (!seg) {
        *error = seg.error();
        return nullptr;
    }
    b->segment_ = std::move(seg).value();
    if (!bind_channels(*b->segment_, master ? "master" : "slave", &b->control_tm_, &b->link_tm_, &b->loops_tm_, error))
        return nullptr;
    if (master) b->master_->control().attach_telemetry(&b->control_tm_, &b->link_tm_);
    else b->slave_->control().attach_telemetry(&b->control_tm_, &b->link_tm_);
    auto ring = ipc::CommandRing::create(telemetry_name(cfg));
    auto acks = b->segment_->writer("command");
    if (!ring || !acks) {
        *error = !ring ? ring.error() : acks.error();
        return nullptr;
    }
    b->commands_ = std::move(ring).value();
    b->command_tm_ = std::move(acks).value();
    if (master) b->master_->attach_commands(*b->commands_, &b->command_tm_);
    else b->slave_->attach_commands(*b->commands_, &b->command_tm_);
    *exit_code = kOk;
    return b;
}

void Box::trip() noexcept {
    if (master_) master_->control().trip();
    else slave_->control().trip();
}

bool Box::script_done() const noexcept { return master_ && master_->control().script_done(); }

bool Box::device_fault() const noexcept {
    return master_ ? master_->control().device_fault() : slave_->control().device_fault();
}

void Box::flush_logs() noexcept {
    if (slave_) slave_->flush_log();
}

void Box::shutdown(const rt::RtPlan& plan) noexcept {
    if (master_) master_->shutdown();          // zero force, close the Falcon
    else slave_->shutdown(plan);                 // hold, then idle
}

void Box::print_summary(std::FILE* out) const {
    if (slave_) {
        slave_->control().print_summary(out);
    } else {
        const app::MasterControlCounters& c = master_->control().counters();
        std::fprintf(out, "falcon: max force feedback %.2f N, pre-contacts %" PRIu64 ", k_p changes %" PRIu64 "\n", c.max_f_m,
                     c.precontacts, c.kp_changes);
    }
    const link::Endpoint& e = link();
    const link::Supervision& s = e.supervision();
    const link::LinkCounters& c = e.counters();
    char rate[16] = "n/a";  // a link never up has no success rate (not 1.000)
    if (s.rated()) std::snprintf(rate, sizeof rate, "%.3f", s.success_rate());
    std::fprintf(out,
                 "link: state %s, sessions %" PRIu64 ", losses %" PRIu64 ", success rate %s, missed cycles %" PRIu64
                 ", packets missing %" PRIu64 ", dropped %" PRIu64 "\n",
                 link::to_string(e.decision().state), c.sessions.load(), c.losses.load(), rate,
                 s.missed_cycles(), s.packets_missing(), c.total_drops());
    std::fprintf(out, "link rtt: n %" PRIu64 ", min %.1f us, mean %.1f us, p99 %.1f us, max %.1f us\n", s.rtt().count(),
                 1e-3 * static_cast<double>(s.rtt().min()), 1e-3 * static_cast<double>(s.rtt().mean()),
                 1e-3 * static_cast<double>(s.rtt().quantile(0.99)), 1e-3 * static_cast<double>(s.rtt().max()));
    for (std::size_t r = 0; r < link::kDropReasons; ++r) {
        const std::uint64_t n = c.drops(static_cast<link::DropReason>(r));
        if (n) std::fprintf(out, "link drops: %s %" PRIu64 "\n", link::to_string(static_cast<link::DropReason>(r)), n);
    }
}

bool Box::write_results(const std::string& path, std::string* error) const {
    if (!master_ || master_->demo() == nullptr) return true;
    std::ofstream f(path);
    if (!f) {
        *error = "cannot write " + path;
        return false;
    }
    const app::DemoOperator& op = *master_->demo();
    f << "trial,done,precontact,abort,ks_si,ks_paper,ks_confidence,k_p_deg_per_m,k_m_n_per_m,squeezes,fitted,attempts,"
         "max_finger_force_n,max_f_m_n,t_start_s,t_end_s\n";
    for (int i = 0; i < op.trials_done(); ++i) {
        const app::TrialResult& r = op.result(i);
        f << i + 1 << ',' << (r.done ? 1 : 0) << ',' << control::to_string(r.precontact) << ','
          << control::to_string(r.abort) << ',' << r.ks_si << ',' << r.ks_paper << ',' << r.ks_confidence << ','
          << r.k_p / control::kRadPerDeg << ',' << r.k_m << ',' << r.squeezes << ',' << r.fitted << ',' << r.attempts << ',' << r.max_finger_force << ','
          << r.max_f_m << ',' << r.t_start << ',' << r.t_end << '\n';
    }
    return static_cast<bool>(f);
}

}  // namespace teleop::teleopd
