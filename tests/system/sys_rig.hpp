// Both boxes in one process, in virtual time: master and slave applications built from real
// config text, joined by the in-memory faulty link, every loop on one LockstepRunner. The same
// steps teleopd runs on the real-time runner; here thousands of ticks take milliseconds.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <unistd.h>

#include "ipc/link/auth.hpp"
#include "ipc/link/memory_link.hpp"
#include "rt/app/master_app.hpp"
#include "rt/app/slave_app.hpp"
#include "rt/config/config.hpp"
#include "rt/lockstep_runner.hpp"

namespace sys_test {

using namespace teleop;

inline std::string temp_key() {
    char dir[] = "/tmp/teleop-sys-XXXXXX";
    if (mkdtemp(dir) == nullptr) return "";
    const std::string path = std::string(dir) + "/link.key";
    std::string err;
    if (!link::write_key_file(path, &err)) std::fprintf(stderr, "key: %s\n", err.c_str());
    return path;
}

inline std::string config_text(const char* role, const std::string& key, const char* extra) {
    std::string t = std::string("role = \"") + role + "\"\n";
    t += std::string("[devices]\n") + (role[0] == 'm' ? "falcon" : "hand") + " = \"emulated\"\n";
    t += "[link]\npeer = \"127.0.0.1\"\npeer_port = " + std::string(role[0] == 'm' ? "2" : "1") +
         "\nbind = \"127.0.0.1\"\nbind_port = " + (role[0] == 'm' ? "1" : "2") + "\nkey_file = \"" + key + "\"\n";
    t += "[rt]\npolicy = \"best_effort\"\n";
    t += extra;
    return t;
}

struct Rig {
    std::string key = temp_key();
    link::MemoryLink wire{7, link::PeerAddr{0x7F000001, 1}, link::PeerAddr{0x7F000001, 2}};
    std::unique_ptr<app::MasterApp> master;
    std::unique_ptr<app::SlaveApp> slave;
    rt::LockstepRunner runner{42};
    std::string error;

    // objects: the slave's [emulation] objects array; trials: how many the scripted operator runs.
    bool build(const char* objects, int trials, const char* master_extra = "", const char* slave_extra = "") {
        config::TeleopConfig mc, sc;
        const std::string me = std::string(master_extra) + "[emulation]\noperator = \"exp2\"\ntrials = " +
                               std::to_string(trials) + "\n";
        const std::string se = std::string(slave_extra) + "[emulation]\nobjects = " + objects + "\n";
        if (!config::parse_config(config_text("master", key, me.c_str()), "master.toml", &mc, &error)) return false;
        if (!config::parse_config(config_text("slave", key, se.c_str()), "slave.toml", &sc, &error)) return false;
        app::MasterOptions mo;
        mo.datagram = &wire.a();
        mo.nonce_seed = 11;
        app::SlaveOptions so;
        so.datagram = &wire.b();
        so.nonce_seed = 22;
        master = app::MasterApp::create(mc, mo, &error);
        if (!master) return false;
        slave = app::SlaveApp::create(sc, so, &error);
        if (!slave) return false;
        if (error = slave->start(); !error.empty()) return false;
        if (error = master->start(); !error.empty()) return false;
        for (auto& l : slave->loops()) runner.add(*l.step, l.period, 0, l.priority, l.name);
        for (auto& l : master->loops()) runner.add(*l.step, l.period, 0, l.priority, l.name);
        runner.add(wire_step_, rt::kMillisecond, 0, 100, "wire");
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
        std::uint64_t ticks = 0;
        void step(rt::Nanos) noexcept override {
            ++ticks;
            const app::SlaveView& s = rig->slave->control().view();
            const app::MasterView& m = rig->master->control().view();
            for (double f : s.force) {
                max_finger_force = f > max_finger_force ? f : max_finger_force;
                if (s.mode == link::Mode::kPreContact && f > max_precontact_force) max_precontact_force = f;
            }
            for (int d = 0; d < 3; ++d) {
                const double t = rig->slave->emulated()->hand().truth(d).torque;
                max_true_torque = t > max_true_torque ? t : max_true_torque;
                const double f = t / 0.05;
                if (s.mode == link::Mode::kPreContact && f > max_true_precontact_force) max_true_precontact_force = f;
            }
            max_f_m = m.f_m > max_f_m ? m.f_m : max_f_m;
        }
    } monitor;

    // Runs until the operator is done or `limit` of virtual time passed; true if done.
    bool run(rt::Nanos limit) {
        for (rt::Nanos t = 0; t < limit; t += 100 * rt::kMillisecond) {
            runner.run_for(100 * rt::kMillisecond);
            if (master->demo()->finished()) return true;
        }
        return false;
    }

private:
    struct WireStep final : rt::Step {
        link::MemoryLink* w;
        explicit WireStep(link::MemoryLink* l) : w(l) {}
        void step(rt::Nanos now) noexcept override { w->advance(now); }
    } wire_step_{&wire};
    struct TraceStep final : rt::Step {
        Rig* rig = nullptr;
        void step(rt::Nanos now) noexcept override {
            const app::MasterView& m = rig->master->control().view();
            const app::SlaveView& s = rig->slave->control().view();
            const auto& h = rig->slave->control().hand();
            std::printf("%7.3f %-11s pc=%-14s sel=%d%d%d z=%.4f kp=%4.0f Fm=%5.2f | mode=%d st=%d c=%d%d%d "
                        "obj=%d F=%5.2f %5.2f %5.2f q=%.3f %.3f %.3f tgt=%.3f %.3f %.3f tau=%.3f true q0=%.4f tau0=%.3f ks=%.3f v%d n=%d conf=%.2f\n",
                        rt::to_seconds(now), rig->master->demo()->phase_name(), control::to_string(m.precontact),
                        m.selected[0], m.selected[1], m.selected[2], m.grip[2], m.k_p / control::kRadPerDeg, m.f_m,
                        static_cast<int>(s.mode), static_cast<int>(s.state), s.contact[0], s.contact[1], s.contact[2],
                        static_cast<int>(rig->slave->emulated()->object()), s.force[0], s.force[1], s.force[2], h.angle[0], h.angle[1], h.angle[2], s.applied[0],
                        s.applied[1], s.applied[2], h.torque[0], rig->slave->emulated()->hand().truth(0).angle, rig->slave->emulated()->hand().truth(0).torque, s.stiffness.ks_si, s.stiffness.valid,
                        s.stiffness.fingers, s.stiffness.confidence);
        }
    } trace_;
};

}  // namespace sys_test
