// Where the felt stiffness goes (issue 11 §1): every tick of a squeeze, the force along the chain
// from the object to the hand, each in Falcon newtons (k_f * mean F_si, Eq. 12) against the grip's
// true z, and one least-squares K_m per stage and squeeze:
//   ideal   the object's static force at the finger angles the master commanded (the formula's chain)
//   link    the object's true force at the finger's true angle (servo lag, drive compliance, guard)
//   slave   the slave's filtered strain-gauge force (the 20-tick filter, the gauge's noise)
//   master  F_m the master commands (one link delay later)
//   hand    the motors' force on the hand (what the operator feels: the Falcon's rendering)
// With FELT_CSV=path set, the samples are written there (docs/felt.png is plotted from them).
#pragma once

#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "drivers/hand_emu/objects.hpp"
#include "rt/world/felt_stiffness.hpp"
#include "tests/system/sys_rig.hpp"

namespace sys_test {

constexpr int kStages = 5;
inline const char* const kStageNames[kStages] = {"ideal", "link", "slave", "master", "hand"};

struct FeltProbe final : teleop::rt::Step {
    Rig* rig = nullptr;
    const teleop::hand_emu::ObjectTable* objects = nullptr;
    double k_f = 0.7, lever = 0.05;
    std::FILE* csv = nullptr;
    bool in_squeeze = false;
    int trial = 0, squeeze = 0;
    teleop::world::SqueezeFit fit[kStages];
    struct Row { int trial; double k_m[kStages]; };
    std::vector<Row> rows;  // one per squeeze

    void begin() {
        for (auto& f : fit) f.begin();
    }
    void end() {
        Row r{trial, {}};
        bool ok = true;
        for (int s = 0; s < kStages; ++s) {
            const teleop::world::SqueezeFeel e = fit[s].end();
            r.k_m[s] = e.k_m;
            ok = ok && e.valid;
        }
        if (ok) rows.push_back(r);
        ++squeeze;
    }
    void step(teleop::rt::Nanos now) noexcept override {
        using namespace teleop;
        const bool sq = std::strcmp(rig->boxes.demo().phase_name(), "squeeze-in") == 0;
        const int t = rig->boxes.demo().trials_done();
        if (sq && !in_squeeze) begin();
        if (!sq && in_squeeze) end();
        in_squeeze = sq;
        trial = t;
        if (!sq) return;
        const app::MasterView& m = rig->master->control().view();
        const app::SlaveView& s = rig->slave->control().view();
        if (!(m.contact[0] && m.contact[1] && m.contact[2])) return;
        const hand_emu::HandEmu& h = rig->boxes.slave_world().hand().hand();
        const hand_emu::HuntCrossley* o = h.object();
        double f[kStages] = {};
        for (int d = 0; d < 3; ++d) {
            const double x = o ? m.target[static_cast<std::size_t>(d)] - o->contact_angle[static_cast<std::size_t>(d)] : 0.0;
            f[0] += o ? hand_emu::contact_torque(*o, x, 0.0) / lever : 0.0;
            f[1] += h.truth(d).torque / lever;
            f[2] += s.force[static_cast<std::size_t>(d)];
        }
        for (int i = 0; i < 3; ++i) f[i] *= k_f / 3.0;
        f[3] = m.f_m;
        const world::MasterWorld& mw = rig->boxes.master_world();
        f[4] = -mw.device().applied_force().z();
        const double z = mw.device().true_position().z();
        for (int i = 0; i < kStages; ++i) fit[i].add(z, f[i]);
        if (csv)
            std::fprintf(csv, "%.4f,%d,%d,%.6f,%.4f,%.4f,%.4f,%.4f,%.4f,%.5f,%.5f\n", rt::to_seconds(now), trial, squeeze,
                         z, f[0], f[1], f[2], f[3], f[4], m.target[0], h.truth(0).angle);
    }
};

}  // namespace sys_test
