// What teleopd publishes in its shared-memory segment (docs/telemetry.md lists every field):
// per box one 1 kHz channel written by the control loop (positions, forces, contact, K_s, k_p,
// state), a 10 Hz "link" channel written by the same loop (RTT, success rate, loss, drops), and a
// 10 Hz "loops" channel written by teleopd's main thread (wake-up latency, overruns per loop).
// One writer thread per channel, as the segment requires.
#pragma once

#include <cstdint>

#include "ipc/link/endpoint.hpp"
#include "ipc/telemetry_schema.hpp"
#include "ipc/telemetry_writer.hpp"
#include "rt/loop_counters.hpp"

namespace teleop::app {

struct SlaveSample {
    std::int64_t t_ns;
    std::uint8_t state, mode, contact, estimating;
    double q1, q2, q3, q_spread;        // rad
    double tau1, tau2, tau3;            // N·m, strain gauges
    double f1, f2, f3;                  // N, F_si (filtered)
    double target1, target2, target3, target_spread;  // rad, applied set-points
    double ks_si, ks_paper, ks_confidence;
    double k_p;                         // rad/m, as the master sent it
    // The guard's interventions so far (control::GuardCounters), by kind.
    std::uint64_t guard_rejected, guard_range, guard_rate, guard_force_cap, guard_coordination;
};

struct MasterSample {
    std::int64_t t_ns;
    std::uint8_t mode, precontact, selected, contact, homed, link_up, slave_state, abort;
    double grip_x, grip_y, grip_z;      // m
    double target1, target2, target3, target_spread;  // rad
    double f1, f2, f3;                  // N, from the slave
    double f_m, force_scale;            // N, Eq. (12) after the link's scale
    double k_p_deg_per_m;
    double ks_paper, ks_confidence;
};

struct LinkSample {
    std::int64_t t_ns;
    std::uint8_t state;
    std::uint8_t pad[7];
    double success_rate;
    double rtt_last_us, rtt_mean_us, rtt_p99_us, rtt_max_us;
    std::uint64_t fresh, sent, missing, dropped, sessions, losses, missed_cycles;
};

struct LoopsSample {
    std::int64_t t_ns;
    double latency_last_us[4], latency_max_us[4];
    std::uint64_t ticks[4], overruns[4];
};

ipc::Schema slave_schema();
ipc::Schema master_schema();

// Fills a LinkSample from the endpoint; call from the link's own thread.
LinkSample link_sample(std::int64_t t_ns, const link::Endpoint& e) noexcept;

}  // namespace teleop::app
