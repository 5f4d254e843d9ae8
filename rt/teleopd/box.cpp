#include "rt/teleopd/box.hpp"

#include <cinttypes>
#include <fstream>

#include "ipc/command_drain.hpp"
#include "rt/app/telemetry.hpp"
#include "rt/teleopd/exit_codes.hpp"
#include "rt/world/world_telemetry.hpp"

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
        app::MasterOptions mo;
        if (cfg.falcon.emulated) {
            b->master_world_ = world::MasterWorld::create(cfg, {}, error);
            if (!b->master_world_) return nullptr;
            mo = b->master_world_->options();
        }
        b->master_ = app::MasterApp::create(cfg, mo, error);
        if (!b->master_) return nullptr;
        if (b->master_world_) b->master_world_->attach(*b->master_);
    } else {
        app::SlaveOptions so;
        if (cfg.hand.emulated) {
            *exit_code = kConfig;  // the emulated world's objects file and names are config (exit 2)
            b->slave_world_ = world::SlaveWorld::create(cfg, error);
            if (!b->slave_world_) return nullptr;
            *exit_code = kLink;
            so = b->slave_world_->options();
        }
        b->slave_ = app::SlaveApp::create(cfg, so, error);
        if (!b->slave_) return nullptr;
        if (b->slave_world_) b->slave_world_->attach(*b->slave_);
    }
    *exit_code = kDevice;
    if (const std::string e = master ? b->master_->start() : b->slave_->start(); !e.empty()) {
        *error = e;
        return nullptr;
    }
    *exit_code = kTelemetry;
    ipc::Schema schema = master ? app::master_schema() : app::slave_schema();
    ipc::add_command_channel(schema);
    if (b->slave_world_) world::add_world_channel(schema);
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
    if (b->slave_world_) {
        auto w = b->segment_->writer("world");
        if (!w) {
            *error = w.error();
            return nullptr;
        }
        b->world_tm_ = std::move(w).value();
        b->slave_world_->attach_telemetry(&b->world_tm_);
    }
    if (master) b->master_->attach_commands(*b->commands_, &b->command_tm_);
    else b->slave_->attach_commands(*b->commands_, &b->command_tm_);
    *exit_code = kOk;
    return b;
}

void Box::trip() noexcept {
    if (master_) master_->control().trip();
    else slave_->control().trip();
}

std::vector<rt::StepLoop> Box::loops() {
    if (master_world_) return master_world_->loops(master_->loops());
    if (slave_world_) return slave_world_->loops(slave_->loops());
    return master_ ? master_->loops() : slave_->loops();
}

bool Box::script_done() const noexcept { return master_world_ && master_world_->script_done(); }

bool Box::device_fault() const noexcept {
    return master_ ? master_->control().device_fault() : slave_->control().device_fault();
}

void Box::flush_logs() noexcept {
    if (slave_) slave_->flush_log();
}

void Box::shutdown(const rt::RtPlan& plan) noexcept {
    if (master_) master_->shutdown();          // zero force, close the Falcon
    else slave_->shutdown(plan, slave_world_ ? slave_world_->device_loop() : nullptr);  // hold, then idle
}

void Box::print_summary(std::FILE* out) const {
    if (slave_) {
        slave_->control().print_summary(out);
        if (slave_world_) slave_world_->print_summary(out);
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
    if (!master_world_ || master_world_->demo() == nullptr) return true;
    std::ofstream f(path);
    if (!f) {
        *error = "cannot write " + path;
        return false;
    }
    const world::DemoOperator& op = *master_world_->demo();
    f << "trial,done,precontact,abort,ks_si,ks_paper,ks_confidence,k_p_deg_per_m,k_m_n_per_m,squeezes,fitted,attempts,"
         "max_finger_force_n,max_f_m_n,t_start_s,t_end_s\n";
    for (int i = 0; i < op.trials_done(); ++i) {
        const world::TrialResult& r = op.result(i);
        f << i + 1 << ',' << (r.done ? 1 : 0) << ',' << control::to_string(r.precontact) << ','
          << control::to_string(r.abort) << ',' << r.ks_si << ',' << r.ks_paper << ',' << r.ks_confidence << ','
          << r.k_p / control::kRadPerDeg << ',' << r.k_m << ',' << r.squeezes << ',' << r.fitted << ',' << r.attempts << ',' << r.max_finger_force << ','
          << r.max_f_m << ',' << r.t_start << ',' << r.t_end << '\n';
    }
    return static_cast<bool>(f);
}

}  // namespace teleop::teleopd
