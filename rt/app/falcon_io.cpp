#include "rt/app/falcon_io.hpp"

namespace teleop::app {

HapticLineage haptic_lineage(const ForceCommand& f, rt::Nanos now) noexcept {
    HapticLineage h;
    const link::Lineage& l = f.lineage;
    if (l.grip == 0) return h;
    h.grip = l.grip;
    h.total = now - l.grip;
    h.master_control = l.command - l.grip;
    h.slave_control = l.slave_control_ns;
    h.can = l.can_ns;
    h.slave_report = l.slave_report_ns;
    // the round trip (command sent -> report taken, our clock) less what the slave held it
    h.link = (f.report_in - l.command) - (h.slave_control + h.can + h.slave_report);
    h.master_force = now - f.report_in;
    return h;
}

void FalconIo::step(rt::Nanos now) noexcept {
    ++counters_.ticks;
    const rt::Nanos t = clock_.device_time(now);
    if (latest(in_, force_)) {
        last_force_ = now;
        have_force_ = true;
    }
    falcon::Vec3 f(force_.force[0], force_.force[1], force_.force[2]);
    const bool zeroed = !have_force_ || now - last_force_ > force_timeout_;
    if (zeroed) {
        f.setZero();
        if (have_force_) ++counters_.force_timeouts;
    }
    driver_.set_force(f);
    driver_.step(t);
    // the force just written: the grip sample it reflects and how long ago (no lineage if zeroed here)
    lineage_ = zeroed ? HapticLineage{} : haptic_lineage(force_, now);

    const falcon::FalconSample& s = driver_.sample();
    GripSample g;
    g.t = now;  // the grip sample's lineage stamp, carried to the force that reflects it
    g.lineage = lineage_;
    for (int i = 0; i < 3; ++i) g.position[static_cast<std::size_t>(i)] = s.position[i];
    g.buttons = s.buttons;
    g.homed = s.homed ? 1 : 0;
    g.valid = s.position_valid && s.fault == falcon::Fault::none ? 1 : 0;
    // not started is the state before the first tick, not a device fault
    g.fault = s.fault == falcon::Fault::not_started ? 0 : static_cast<std::uint8_t>(s.fault);
    g.io_samples_dropped = counters_.samples_dropped;
    g.io_force_timeouts = counters_.force_timeouts;
    if (!out_.try_push(g)) ++counters_.samples_dropped;
}

}  // namespace teleop::app
