#include "rt/app/telemetry.hpp"

#include <cstddef>

namespace teleop::app {
namespace {

#define F(ch, S, m, unit) TELEOP_TELEMETRY_FIELD(ch, S, m, unit)

void link_channel(ipc::Schema& s) {
    auto& ch = s.channel("link", 10.0, 256);
    ch.sample_size(sizeof(LinkSample));
    F(ch, LinkSample, t_ns, "ns");
    F(ch, LinkSample, state, "");
    F(ch, LinkSample, success_rate, "");
    F(ch, LinkSample, rtt_last_us, "us");
    F(ch, LinkSample, rtt_mean_us, "us");
    F(ch, LinkSample, rtt_p99_us, "us");
    F(ch, LinkSample, rtt_max_us, "us");
    F(ch, LinkSample, fresh, "");
    F(ch, LinkSample, sent, "");
    F(ch, LinkSample, missing, "");
    F(ch, LinkSample, dropped, "");
    F(ch, LinkSample, sessions, "");
    F(ch, LinkSample, losses, "");
    F(ch, LinkSample, missed_cycles, "");
}

void loops_channel(ipc::Schema& s) {
    auto& ch = s.channel("loops", 10.0, 256);
    ch.sample_size(sizeof(LoopsSample));
    F(ch, LoopsSample, t_ns, "ns");
    static const char* kLat[] = {"latency_us_0", "latency_us_1", "latency_us_2", "latency_us_3"};
    static const char* kMax[] = {"latency_max_us_0", "latency_max_us_1", "latency_max_us_2", "latency_max_us_3"};
    static const char* kTicks[] = {"ticks_0", "ticks_1", "ticks_2", "ticks_3"};
    static const char* kOver[] = {"overruns_0", "overruns_1", "overruns_2", "overruns_3"};
    for (std::uint32_t i = 0; i < 4; ++i) {
        ch.field_at(kLat[i], ipc::FieldType::f64, "us", static_cast<std::uint32_t>(offsetof(LoopsSample, latency_last_us) + 8 * i));
        ch.field_at(kMax[i], ipc::FieldType::f64, "us", static_cast<std::uint32_t>(offsetof(LoopsSample, latency_max_us) + 8 * i));
        ch.field_at(kTicks[i], ipc::FieldType::u64, "", static_cast<std::uint32_t>(offsetof(LoopsSample, ticks) + 8 * i));
        ch.field_at(kOver[i], ipc::FieldType::u64, "", static_cast<std::uint32_t>(offsetof(LoopsSample, overruns) + 8 * i));
    }
}

}  // namespace

ipc::Schema slave_schema() {
    ipc::Schema s;
    auto& ch = s.channel("slave", 1000.0, 8192);
    ch.sample_size(sizeof(SlaveSample));
    F(ch, SlaveSample, t_ns, "ns");
    F(ch, SlaveSample, state, "");
    F(ch, SlaveSample, mode, "");
    F(ch, SlaveSample, contact, "");
    F(ch, SlaveSample, estimating, "");
    F(ch, SlaveSample, q1, "rad");
    F(ch, SlaveSample, q2, "rad");
    F(ch, SlaveSample, q3, "rad");
    F(ch, SlaveSample, q_spread, "rad");
    F(ch, SlaveSample, tau1, "N*m");
    F(ch, SlaveSample, tau2, "N*m");
    F(ch, SlaveSample, tau3, "N*m");
    F(ch, SlaveSample, f1, "N");
    F(ch, SlaveSample, f2, "N");
    F(ch, SlaveSample, f3, "N");
    F(ch, SlaveSample, target1, "rad");
    F(ch, SlaveSample, target2, "rad");
    F(ch, SlaveSample, target3, "rad");
    F(ch, SlaveSample, target_spread, "rad");
    F(ch, SlaveSample, ks_si, "N*m/rad^n");
    F(ch, SlaveSample, ks_paper, "");
    F(ch, SlaveSample, ks_confidence, "");
    F(ch, SlaveSample, k_p, "rad/m");
    F(ch, SlaveSample, guard_rejected, "");
    F(ch, SlaveSample, guard_range, "");
    F(ch, SlaveSample, guard_rate, "");
    F(ch, SlaveSample, guard_force_cap, "");
    F(ch, SlaveSample, guard_coordination, "");
    link_channel(s);
    loops_channel(s);
    return s;
}

ipc::Schema master_schema() {
    ipc::Schema s;
    auto& ch = s.channel("master", 1000.0, 8192);
    ch.sample_size(sizeof(MasterSample));
    F(ch, MasterSample, t_ns, "ns");
    F(ch, MasterSample, mode, "");
    F(ch, MasterSample, precontact, "");
    F(ch, MasterSample, selected, "");
    F(ch, MasterSample, contact, "");
    F(ch, MasterSample, homed, "");
    F(ch, MasterSample, link_up, "");
    F(ch, MasterSample, slave_state, "");
    F(ch, MasterSample, abort, "");
    F(ch, MasterSample, grip_x, "m");
    F(ch, MasterSample, grip_y, "m");
    F(ch, MasterSample, grip_z, "m");
    F(ch, MasterSample, target1, "rad");
    F(ch, MasterSample, target2, "rad");
    F(ch, MasterSample, target3, "rad");
    F(ch, MasterSample, target_spread, "rad");
    F(ch, MasterSample, f1, "N");
    F(ch, MasterSample, f2, "N");
    F(ch, MasterSample, f3, "N");
    F(ch, MasterSample, f_m, "N");
    F(ch, MasterSample, force_scale, "");
    F(ch, MasterSample, k_p_deg_per_m, "deg/m");
    F(ch, MasterSample, ks_paper, "");
    F(ch, MasterSample, ks_confidence, "");
    link_channel(s);
    loops_channel(s);
    return s;
}

LinkSample link_sample(std::int64_t t_ns, const link::Endpoint& e) noexcept {
    LinkSample l{};
    l.t_ns = t_ns;
    l.state = static_cast<std::uint8_t>(e.decision().state);
    const link::Supervision& s = e.supervision();
    l.success_rate = s.success_rate();
    l.rtt_last_us = static_cast<double>(s.rtt().last()) * 1e-3;
    l.rtt_mean_us = static_cast<double>(s.rtt().mean()) * 1e-3;
    l.rtt_p99_us = static_cast<double>(s.rtt().quantile(0.99)) * 1e-3;
    l.rtt_max_us = static_cast<double>(s.rtt().max()) * 1e-3;
    const link::LinkCounters& c = e.counters();
    l.fresh = c.fresh.load(std::memory_order_relaxed);
    l.sent = c.sent.load(std::memory_order_relaxed);
    l.missing = s.packets_missing();
    l.dropped = c.total_drops();
    l.sessions = c.sessions.load(std::memory_order_relaxed);
    l.losses = c.losses.load(std::memory_order_relaxed);
    l.missed_cycles = s.missed_cycles();
    return l;
}

#undef F

}  // namespace teleop::app
