// How a box describes its loops: every loop of both boxes ticks at the 1 kHz of §3.1 (the period
// below is the one home of that rate), described once as an rt::StepLoop for either runner, and
// the control core's tick-counted times are derived from that period at wiring time.
#pragma once

#include "control/config.hpp"
#include "rt/config/config.hpp"
#include "rt/loop_config.hpp"

namespace teleop::app {

inline constexpr rt::Nanos kTickPeriod = rt::kMillisecond;

inline rt::StepLoop box_loop(rt::Step* step, const char* name, const config::LoopRt& r) {
    rt::StepLoop l;
    l.step = step;
    l.config.name = name;
    l.config.period = kTickPeriod;
    l.config.priority = r.priority;
    l.config.cpu = r.cpu;
    return l;
}

// `c` with the tick rate of the loops that feed the estimator and run the pre-contact.
inline control::ControlConfig at_tick_rate(control::ControlConfig c) {
    c.estimator.tick_rate_hz = rt::rate_hz(kTickPeriod);
    c.precontact.tick_rate_hz = rt::rate_hz(kTickPeriod);
    return c;
}

}  // namespace teleop::app
