#include "rt/app/falcon_io.hpp"

namespace teleop::app {

void FalconIo::step(rt::Nanos now) noexcept {
    ++counters_.ticks;
    const rt::Nanos t = clock_.device_time(now);
    if (latest(in_, force_)) {
        last_force_ = now;
        have_force_ = true;
    }
    falcon::Vec3 f(force_.force[0], force_.force[1], force_.force[2]);
    if (!have_force_ || now - last_force_ > force_timeout_) {
        f.setZero();
        if (have_force_) ++counters_.force_timeouts;
    }
    driver_.set_force(f);
    driver_.step(t);

    const falcon::FalconSample& s = driver_.sample();
    GripSample g;
    g.t = now;
    for (int i = 0; i < 3; ++i) g.position[static_cast<std::size_t>(i)] = s.position[i];
    g.buttons = s.buttons;
    g.homed = s.homed ? 1 : 0;
    g.valid = s.position_valid && s.fault == falcon::Fault::none ? 1 : 0;
    // not started is the state before the first tick, not a device fault
    g.fault = s.fault == falcon::Fault::not_started ? 0 : static_cast<std::uint8_t>(s.fault);
    if (!out_.try_push(g)) ++counters_.samples_dropped;
}

}  // namespace teleop::app
