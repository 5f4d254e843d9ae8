#include "tools/bench-link/app_ticks.hpp"

#include <ctime>
#include <memory>

#include "rt/world/lockstep_rig.hpp"
#include "rt/lockstep_runner.hpp"
#include "tests/support/objects_file.hpp"  // the objects file in the source tree, as the suites find it

namespace teleop::bench {
namespace {

double now_us() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e6 * static_cast<double>(ts.tv_sec) + 1e-3 * static_cast<double>(ts.tv_nsec);
}

// Times the wrapped step into *acc (and *device when it is the box's device loop).
struct Timed final : rt::Step {
    rt::Step* inner;
    double* acc;
    double* device;
    Timed(rt::Step* s, double* a, double* d) : inner(s), acc(a), device(d) {}
    void step(rt::Nanos now) noexcept override {
        const double t0 = now_us();
        inner->step(now);
        const double dt = now_us() - t0;
        *acc += dt;
        if (device) *device += dt;
    }
};

}  // namespace

bool app_ticks(double seconds, AppTicks* out, std::string* error) {
    world::LockstepRig rig;
    world::RigSpec spec;
    spec.objects = R"(["plush-doll", "ocean-ball", "tennis-ball", "toy-egg"])";
    spec.objects_file = test::objects_file();
    spec.trials = 4;
    if (!rig.build(spec, error)) return false;
    double m_acc = 0, s_acc = 0, m_dev = 0, s_dev = 0;
    std::vector<std::unique_ptr<Timed>> timed;
    rt::LockstepRunner runner(42);
    const rt::StepLoop w = rig.wire_loop();
    runner.add(*w.step, w.config);
    bool first = true;
    for (const rt::StepLoop& l : rig.slave_loops()) {
        timed.push_back(std::make_unique<Timed>(l.step, &s_acc, first ? &s_dev : nullptr));
        runner.add(*timed.back(), l.config);
        first = false;
    }
    first = true;
    for (const rt::StepLoop& l : rig.master_loops()) {
        timed.push_back(std::make_unique<Timed>(l.step, &m_acc, first ? &m_dev : nullptr));
        runner.add(*timed.back(), l.config);
        first = false;
    }
    const int ticks = static_cast<int>(seconds * 1000);
    for (int i = 0; i < ticks; ++i) {
        m_acc = s_acc = m_dev = s_dev = 0;
        runner.run_for(rt::kMillisecond);
        out->master_us.push_back(m_acc);
        out->slave_us.push_back(s_acc);
        out->master_device_us.push_back(m_dev);
        out->slave_device_us.push_back(s_dev);
    }
    return true;
}

}  // namespace teleop::bench
