#include "tools/bench-link/app_ticks.hpp"

#include <cstdlib>
#include <ctime>
#include <memory>

#include "rt/lockstep_runner.hpp"
#include "rt/world/lockstep_rig.hpp"
#include "tests/support/objects_file.hpp"  // the objects file in the source tree, as the suites find it

namespace teleop::bench {
namespace {

double now_us() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e6 * static_cast<double>(ts.tv_sec) + 1e-3 * static_cast<double>(ts.tv_nsec);
}

double cpu_s() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Times the wrapped step into *acc.
struct Timed final : rt::Step {
    rt::Step* inner;
    double* acc;
    Timed(rt::Step* s, double* a) : inner(s), acc(a) {}
    void step(rt::Nanos now) noexcept override {
        const double t0 = now_us();
        inner->step(now);
        *acc += now_us() - t0;
    }
};

// The device loop as the rig runs it (world first, then the product's I/O step), each half
// timed on its own.
struct TimedDeviceLoop final : rt::Step {
    rt::Step* world;
    rt::Step* io;
    double* world_acc;
    double* io_acc;
    TimedDeviceLoop(rt::Step* w, rt::Step* i, double* wa, double* ia) : world(w), io(i), world_acc(wa), io_acc(ia) {}
    void step(rt::Nanos now) noexcept override {
        const double t0 = now_us();
        world->step(now);
        const double t1 = now_us();
        io->step(now);
        *world_acc += t1 - t0;
        *io_acc += now_us() - t1;
    }
};

bool build(world::LockstepRig& rig, std::string* error) {
    world::RigSpec spec;
    spec.objects = R"(["plush-doll", "ocean-ball", "tennis-ball", "toy-egg"])";
    spec.objects_file = test::objects_file();
    spec.trials = 4;
    return rig.build(spec, error);
}

// One box: its world + product loops, timed, into the runner; accumulators in out->loops.
// `world_after`: what the world runs before the device loop's second release (the slave's bus up
// to hand-io's set-points, rt/world/chain.hpp), timed into the world; nullptr: nothing.
void add_box(rt::LockstepRunner& runner, const char* box, rt::Step& world, rt::Step* world_after,
             std::vector<rt::StepLoop> product, AppTicks* out, std::vector<double>& acc,
             std::vector<std::unique_ptr<rt::Step>>& keep) {
    const std::size_t first = out->loops.size();
    out->loops.push_back({std::string(box) + "/world", true, {}});
    for (const rt::StepLoop& l : product) out->loops.push_back({std::string(box) + "/" + l.config.name, false, {}});
    if (out->loops.size() > acc.capacity()) std::abort();  // would move what the timers point at
    acc.resize(out->loops.size(), 0.0);
    for (std::size_t i = 0; i < product.size(); ++i) {
        double* a = &acc[first + 1 + i];
        if (i == 0)
            keep.push_back(std::make_unique<TimedDeviceLoop>(&world, product[0].step, &acc[first], a));
        else
            keep.push_back(std::make_unique<Timed>(product[i].step, a));
        rt::Step& step = *keep.back();
        rt::LoopConfig c = product[i].config;
        if (c.after != nullptr) {  // the loop's second release (hand-io's set-points) counts in its time
            if (i == 0 && world_after != nullptr)
                keep.push_back(std::make_unique<TimedDeviceLoop>(world_after, c.after, &acc[first], a));
            else
                keep.push_back(std::make_unique<Timed>(c.after, a));
            c.after = keep.back().get();
        }
        runner.add(step, c);
    }
}

}  // namespace

bool app_ticks(double seconds, AppTicks* out, std::string* error) {
    const int ticks = static_cast<int>(seconds * 1000);
    {
        world::LockstepRig rig;
        if (!build(rig, error)) return false;
        rt::LockstepRunner runner(42);
        const rt::StepLoop w = rig.wire_loop();
        runner.add(*w.step, w.config);
        std::vector<double> acc;
        acc.reserve(64);  // the timers hold pointers into it: it must never reallocate
        std::vector<std::unique_ptr<rt::Step>> keep;
        const std::size_t slave_first = out->loops.size();
        add_box(runner, "slave", rig.slave_world(), rig.slave_world().before_setpoints(), rig.slave().loops(), out, acc,
                keep);
        const std::size_t master_first = out->loops.size();
        add_box(runner, "master", rig.master_world(), nullptr, rig.master().loops(), out, acc, keep);
        for (int i = 0; i < ticks; ++i) {
            std::fill(acc.begin(), acc.end(), 0.0);
            runner.run_for(rt::kMillisecond);
            double s = 0, m = 0;
            for (std::size_t k = 0; k < acc.size(); ++k) {
                out->loops[k].us.push_back(acc[k]);
                (k < master_first ? s : m) += acc[k];
            }
            out->slave_us.push_back(s);
            out->master_us.push_back(m);
            out->slave_device_us.push_back(acc[slave_first] + acc[slave_first + 1]);
            out->master_device_us.push_back(acc[master_first] + acc[master_first + 1]);
        }
    }
    // The speed-up as the suites and the demo run the rig: its own loops, no timers in them.
    world::LockstepRig rig;
    if (!build(rig, error)) return false;
    rt::LockstepRunner runner(42);
    const rt::StepLoop w = rig.wire_loop();
    runner.add(*w.step, w.config);
    for (const rt::StepLoop& l : rig.slave_loops()) runner.add(*l.step, l.config);
    for (const rt::StepLoop& l : rig.master_loops()) runner.add(*l.step, l.config);
    const double c0 = cpu_s();
    runner.run_for(static_cast<rt::Nanos>(ticks) * rt::kMillisecond);
    const double cpu = cpu_s() - c0;
    out->lockstep_speedup = cpu > 0 ? seconds / cpu : 0;
    return true;
}

}  // namespace teleop::bench
