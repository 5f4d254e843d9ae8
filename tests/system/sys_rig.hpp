// The system suites' rig: both boxes (rt/world/lockstep_rig.hpp) on one LockstepRunner, with a
// monitor of the safety invariants and, with SYS_TRACE set, a 50 Hz trace of both views.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "control/hand_shape.hpp"
#include "rt/world/lockstep_rig.hpp"
#include "rt/lockstep_runner.hpp"
#include "tests/support/objects_file.hpp"

namespace sys_test {

using namespace teleop;

struct Rig {
    world::LockstepRig boxes;
    link::MemoryLink& wire = boxes.wire();
    app::MasterApp* master = nullptr;
    app::SlaveApp* slave = nullptr;
    rt::LockstepRunner runner{42};
    std::string error;
    world::RigSpec spec;  // set spec.demo (the operator's plan, squeezes) before build()

    // objects: the slave's [emulation] objects array; trials: how many the scripted operator runs.
    bool build(const char* objects, int trials, const char* master_extra = "", const char* slave_extra = "",
               unsigned seed = 1) {
        spec.seed = seed;
        if (const char* s = std::getenv("SYS_SEED")) spec.seed = static_cast<unsigned>(std::atoi(s));
        spec.objects = objects;
        if (spec.objects_file.empty()) spec.objects_file = test::objects_file();
        spec.trials = trials;
        spec.master_extra = master_extra;
        spec.slave_extra = slave_extra;
        if (!boxes.build(spec, &error)) return false;
        master = &boxes.master();
        slave = &boxes.slave();
        boxes.add_loops(runner);
        monitor.rig = this;
        runner.add(monitor, rt::kMillisecond, 0, -2, "monitor");
        if (std::getenv("SYS_TRACE") != nullptr) {
            trace_.rig = this;
            runner.add(trace_, 20 * rt::kMillisecond, 0, -1, "trace");
        }
        return true;
    }

    // Every tick, after both boxes: the safety invariants of shared/DESIGN.md, as far as the
    // applications' views show them. Violations are counted, the worst values kept.
    struct Monitor final : rt::Step {
        Rig* rig = nullptr;
        double max_finger_force = 0.0, max_precontact_force = 0.0, max_f_m = 0.0, max_true_torque = 0.0;
        double max_true_precontact_force = 0.0;  // from the physics' joint torque, same lever
        double t_max_true_precontact = 0.0;      // s, when it was seen
        std::uint64_t ticks = 0;
        void step(rt::Nanos now) noexcept override {
            ++ticks;
            const app::SlaveView& s = rig->slave->control().view();
            const app::MasterView& m = rig->master->control().view();
            for (double f : s.force) {
                max_finger_force = f > max_finger_force ? f : max_finger_force;
                if (s.mode == link::Mode::kPreContact && f > max_precontact_force) max_precontact_force = f;
            }
            for (int d = 0; d < 3; ++d) {
                const double t = rig->boxes.slave_world().hand().hand().truth(d).torque;
                max_true_torque = t > max_true_torque ? t : max_true_torque;
                const double f = t / control::kFingerLeverM;
                if (s.mode == link::Mode::kPreContact && f > max_true_precontact_force) {
                    max_true_precontact_force = f;
                    t_max_true_precontact = rt::to_seconds(now);
                }
            }
            max_f_m = m.f_m > max_f_m ? m.f_m : max_f_m;
        }
    } monitor;

    // Runs until the operator is done or `limit` of virtual time passed; true if done.
    bool run(rt::Nanos limit) {
        for (rt::Nanos t = 0; t < limit; t += 100 * rt::kMillisecond) {
            runner.run_for(100 * rt::kMillisecond);
            if (boxes.demo().finished()) return true;
        }
        return false;
    }

private:
    struct TraceStep final : rt::Step {
        Rig* rig = nullptr;
        void step(rt::Nanos now) noexcept override {
            const app::MasterView& m = rig->master->control().view();
            const app::SlaveView& s = rig->slave->control().view();
            const auto& h = rig->slave->control().hand();
            std::printf("%7.3f %-11s pc=%-14s sel=%d%d%d z=%.4f kp=%4.0f Fm=%5.2f | mode=%d st=%d c=%d%d%d "
                        "obj=%d F=%5.2f %5.2f %5.2f q=%.3f %.3f %.3f tgt=%.3f %.3f %.3f tau=%.3f true q0=%.4f tau0=%.3f ks=%.3f v%d n=%d conf=%.2f\n",
                        rt::to_seconds(now), rig->boxes.demo().phase_name(), control::to_string(m.precontact),
                        m.selected[0], m.selected[1], m.selected[2], m.grip[2], m.k_p / control::kRadPerDeg, m.f_m,
                        static_cast<int>(s.mode), static_cast<int>(s.state), s.contact[0], s.contact[1], s.contact[2],
                        static_cast<int>(rig->boxes.slave_world().hand().object()), s.force[0], s.force[1], s.force[2], h.angle[0], h.angle[1], h.angle[2], s.applied[0],
                        s.applied[1], s.applied[2], h.torque[0], rig->boxes.slave_world().hand().hand().truth(0).angle, rig->boxes.slave_world().hand().hand().truth(0).torque, s.stiffness.ks_si, s.stiffness.valid,
                        s.stiffness.fingers, s.stiffness.confidence);
        }
    } trace_;
};

// Runs the rig in 1 ms steps until `pred` holds or `limit` passes; true if it held.
template <class P>
bool run_until(Rig& rig, rt::Nanos limit, P pred) {
    for (rt::Nanos t = 0; t < limit; t += rt::kMillisecond) {
        rig.runner.run_for(rt::kMillisecond);
        if (pred()) return true;
    }
    return false;
}

}  // namespace sys_test
