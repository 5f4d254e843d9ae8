#include "rt/teleopd/box.hpp"

#include <cinttypes>

#include "ipc/command_drain.hpp"
#include "rt/teleopd/exit_codes.hpp"

namespace teleop::teleopd {
namespace {

bool bind_channels(ipc::Segment& seg, const char* control, ipc::ChannelWriter* c, ipc::ChannelWriter* l,
                   ipc::ChannelWriter* p, ipc::ChannelWriter* w, std::string* error) {
    auto rc = seg.writer(control);
    auto rl = seg.writer("link");
    auto rp = seg.writer("loops");
    auto rw = seg.writer("latency");
    for (auto* r : {&rc, &rl, &rp, &rw})
        if (!*r) { *error = r->error(); return false; }
    *c = std::move(rc).value();
    *l = std::move(rl).value();
    *p = std::move(rp).value();
    *w = std::move(rw).value();
    return true;
}

}  // namespace

std::string telemetry_name(const config::TeleopConfig& cfg) {
    return cfg.telemetry_name.empty() ? config::to_string(cfg.role) : cfg.telemetry_name;
}

std::unique_ptr<Box> Box::create(const config::TeleopConfig& cfg, std::string* error, int* exit_code) {
    std::unique_ptr<Box> b(new Box());
    // The one place the role matters.
    b->app_ = cfg.role == config::Role::kMaster ? make_master_box(cfg, error, exit_code)
                                                : make_slave_box(cfg, error, exit_code);
    if (!b->app_) return nullptr;
    BoxApp& app = *b->app_;
    *exit_code = kDevice;
    if (const std::string e = app.start(); !e.empty()) {
        *error = e;
        return nullptr;
    }
    *exit_code = kTelemetry;
    ipc::Schema schema = app.schema();
    ipc::add_command_channel(schema);
    app.add_world_channel(schema);
    auto seg = ipc::Segment::create(telemetry_name(cfg), schema);
    if (!seg) {
        *error = seg.error();
        return nullptr;
    }
    b->segment_ = std::move(seg).value();
    if (!bind_channels(*b->segment_, app.control_channel(), &b->control_tm_, &b->link_tm_, &b->loops_tm_, &b->latency_tm_, error))
        return nullptr;
    app.attach_telemetry(&b->control_tm_, &b->link_tm_);
    auto ring = ipc::CommandRing::create(telemetry_name(cfg));
    auto acks = b->segment_->writer("command");
    if (!ring || !acks) {
        *error = !ring ? ring.error() : acks.error();
        return nullptr;
    }
    b->commands_ = std::move(ring).value();
    b->command_tm_ = std::move(acks).value();
    if (std::string e = app.attach_world_telemetry(*b->segment_); !e.empty()) {
        *error = std::move(e);
        return nullptr;
    }
    app.attach_commands(*b->commands_, &b->command_tm_);
    *exit_code = kOk;
    return b;
}

void Box::print_summary(std::FILE* out) const {
    app_->print_summary(out);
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
    // the network's round trip, timestamped at the datagrams (docs/protocol.md), and the peer's clock
    std::fprintf(out, "link rtt: n %" PRIu64 ", min %.1f us, mean %.1f us, p50 %.0f us, p99 %.1f us, max %.1f us, peer clock %+.1f us\n",
                 s.rtt().count(), 1e-3 * static_cast<double>(s.rtt().min()), 1e-3 * static_cast<double>(s.rtt().mean()),
                 1e-3 * static_cast<double>(s.rtt().quantile(0.5)), 1e-3 * static_cast<double>(s.rtt().quantile(0.99)),
                 1e-3 * static_cast<double>(s.rtt().max()), 1e-3 * static_cast<double>(e.peer_clock_offset()));
    for (std::size_t r = 0; r < link::kDropReasons; ++r) {
        const std::uint64_t n = c.drops(static_cast<link::DropReason>(r));
        if (n) std::fprintf(out, "link drops: %s %" PRIu64 "\n", link::to_string(static_cast<link::DropReason>(r)), n);
    }
}

}  // namespace teleop::teleopd
