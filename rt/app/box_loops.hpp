// How a box describes its loops: every loop of both boxes ticks at one period, the 1 kHz of §3.1
// unless `rt.period_us` says otherwise (only a machine that cannot run 1 kHz loops, the rt tier
// under software emulation, docs/rt-tier.md), described once as an rt::StepLoop for either runner;
// the control core's tick-counted times are derived from that period at wiring time.
#pragma once

#include "control/config.hpp"
#include "rt/config/config.hpp"
#include "rt/loop_config.hpp"

namespace teleop::app {

// The one home of the box's loop period.
inline rt::Nanos tick_period(const config::RtSettings& r) {
    return static_cast<rt::Nanos>(r.period_us) * rt::kMicrosecond;
}

// `phase`: the loop's first release after the runners' start (0: the device loop; the control
// loops take control_phase below).
inline rt::StepLoop box_loop(rt::Step* step, const char* name, const config::RtSettings& rt,
                             const config::LoopRt& r, rt::Nanos phase = 0) {
    rt::StepLoop l;
    l.step = step;
    l.config.name = name;
    l.config.period = tick_period(rt);
    l.config.phase = phase;
    l.config.priority = r.priority;
    l.config.cpu = r.cpu;
    return l;
}

// When, after its release, the slave's hand-io thread sends the tick's set-points (its second
// release, LoopConfig::after): late enough that slave control, released with it at a lower
// priority, has produced this tick's set-points, so they leave in the same ms (docs/performance.md
// §1); early enough that they are on the wire while the pucks' replies are: measured on the
// emulated bus, the worst 1 ms window is the whole tick's (69.5 %) up to 430 µs and over the 70 %
// budget past it (docs/can-schedule.md, "The split tick, measured"; test_world_can_budget).
inline rt::Nanos setpoint_offset(const config::RtSettings& r) { return tick_period(r) / 5; }

// How long after its device loop a box's control loop (master-link, slave-link) and the slave's
// estimator are released: long enough that the device loop has pushed this tick's sample (grip,
// strain) before control reads its ring. Released at the same instant, priority orders the two
// only on one CPU; on two they run at once and control often read the previous ms's sample (one
// tick more in `master_control` and `slave_report`, docs/performance.md §1). A tenth of the period
// (100 µs at 1 kHz) covers the device tick (the emulated hand's physics, ~25 µs, runs first in
// hand-io) and the spread of the two wake-ups. Its bound: slave control must have produced the
// set-points before hand-io's set-point release, so control_phase + its wake-up and tick (a few µs)
// < setpoint_offset; at a tenth against a fifth that leaves another tenth. The estimator takes the
// same phase so that it still follows slave control (lower priority), as in lockstep before.
inline rt::Nanos control_phase(const config::RtSettings& r) { return tick_period(r) / 10; }

// `c` with the tick rate of the loops that feed the estimator and run the pre-contact.
inline control::ControlConfig at_tick_rate(control::ControlConfig c, const config::RtSettings& rt) {
    c.estimator.tick_rate_hz = rt::rate_hz(tick_period(rt));
    c.precontact.tick_rate_hz = rt::rate_hz(tick_period(rt));
    return c;
}

}  // namespace teleop::app
