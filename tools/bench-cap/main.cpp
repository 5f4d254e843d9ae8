// bench-cap: how far the true finger force goes past the slave's force caps at each loop period
// (rt.period_us), in lockstep (virtual time, deterministic). For each of Exp. 2's four objects,
// each period and each seed (emulation.seed and the runner's), the scripted operator runs one
// variable-mapping trial (pre-contact, K_s, k_p, three squeezes). Prints `key: value` lines, the
// worst over the seeds, for OBJECT (plush-doll ...) and P (1, 2, 5, 10 ms):
//   cap_true_max_n.OBJECT.Pms        the largest true fingertip force, joint torque through the
//                                    drive / lever, of any physics sub-step (0.25 ms)
//   cap_seen_max_n.OBJECT.Pms        the largest force the product saw (the filtered F_si the guard uses)
//   cap_reported_max_n.OBJECT.Pms    the largest F_si the master received (Eq. (12)'s feedback
//                                    mean: the rt tier's netem "max finger" column)
//   cap_true_precontact_max_n.OBJECT.Pms  the true force while the master's mode was pre-contact
//                                    (sampled every 1 ms; the 2 N cap)
//   cap_trials_done.OBJECT.Pms       trials done / seeds
//   cap_held_*.OBJECT.Pms            over the finger-ms the true force was over 6.5 N outside the
//                                    pre-contact (all seeds): how many (held_ms), and the mean and
//                                    sd of seen - true and reported - true there (N)
// and, with --verbose, one line per run. Usage: bench-cap [--seeds N] [--periods-ms 1,2,5,10]
// [--objects a,b] [--f-squeeze N] [--verbose]; --f-squeeze sets the felt force at which the
// operator's squeeze turns back (default 1.8 N): one it cannot feel keeps pressing into the cap. docs/mapping.md "The slave's guard" has the figures and the model.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "control/hand_shape.hpp"
#include "rt/lockstep_runner.hpp"
#include "rt/version.hpp"
#include "rt/world/lockstep_rig.hpp"
#include "tests/support/objects_file.hpp"

using namespace teleop;

namespace {

constexpr double kLever = control::kFingerLeverM;  // m: fingertip force = joint torque / lever

struct Worst {
    double true_max = 0, seen_max = 0, reported_max = 0, true_pc = 0;
    // at the tick-sampled true peak: what the guard saw and how fast the link closed
    double at_seen = 0, at_qdot = 0, at_t = 0;
    int done = 0;
    const char* precontact = "-";  // the trial's pre-contact outcome (verbose lines)
    // finger-ticks held near the grasp cap (true force over kHeldN): the views' error against the
    // truth there, where the true force barely moves, is the strain gauges' noise through each mean
    std::uint64_t held = 0;
    double seen_err_sum = 0, seen_err_sq = 0, rep_err_sum = 0, rep_err_sq = 0;
    void add(const Worst& o) {
        true_max = std::max(true_max, o.true_max);
        seen_max = std::max(seen_max, o.seen_max);
        reported_max = std::max(reported_max, o.reported_max);
        true_pc = std::max(true_pc, o.true_pc);
        done += o.done;
        held += o.held;
        seen_err_sum += o.seen_err_sum;
        seen_err_sq += o.seen_err_sq;
        rep_err_sum += o.rep_err_sum;
        rep_err_sq += o.rep_err_sq;
    }
    static double sd(double sum, double sq, std::uint64_t n) {
        if (n < 2) return 0;
        const double m = sum / static_cast<double>(n), v = sq / static_cast<double>(n) - m * m;
        return v > 0 ? std::sqrt(v) : 0;
    }
};
constexpr double kHeldN = 6.5;

// Every 1 ms after both boxes: the product's filtered view and the physics, by mode.
struct Monitor final : rt::Step {
    world::LockstepRig* rig = nullptr;
    Worst w;
    double tick_true = 0;
    std::array<double, 3> q_prev{};
    void step(rt::Nanos now) noexcept override {
        const app::SlaveView& s = rig->slave().control().view();
        const bool pc = s.mode == link::Mode::kPreContact;
        for (int d = 0; d < 3; ++d) {
            const auto u = static_cast<std::size_t>(d);
            const hand_emu::DigitTruth t = rig->slave_world().hand().hand().truth(d);
            const double f = t.torque / kLever, qdot = (t.angle - q_prev[u]) / 1e-3;
            q_prev[u] = t.angle;
            w.seen_max = std::max(w.seen_max, s.force[u]);
            const double rep = rig->master().control().view().finger_force[u];
            w.reported_max = std::max(w.reported_max, rep);
            if (f > kHeldN && !pc) {
                ++w.held;
                w.seen_err_sum += s.force[u] - f;
                w.seen_err_sq += (s.force[u] - f) * (s.force[u] - f);
                w.rep_err_sum += rep - f;
                w.rep_err_sq += (rep - f) * (rep - f);
            }
            if (pc) w.true_pc = std::max(w.true_pc, f);
            if (f > tick_true) {
                tick_true = f;
                w.at_seen = s.force[u];
                w.at_qdot = qdot;
                w.at_t = rt::to_seconds(now);
            }
        }
    }
};

Worst run_one(const std::string& object, int period_us, unsigned seed, double f_squeeze, std::string* err) {
    world::LockstepRig rig;
    world::RigSpec spec;
    spec.objects = "[\"" + object + "\"]";
    spec.objects_file = test::objects_file();
    spec.trials = 1;
    spec.seed = seed;
    if (f_squeeze > 0) spec.demo.f_squeeze = f_squeeze;
    const std::string extra = period_us == 1000 ? "" : "period_us = " + std::to_string(period_us) + "\n";
    spec.master_extra = extra;
    spec.slave_extra = extra;
    Worst w;
    if (!rig.build(spec, err)) return w;
    rt::LockstepRunner runner(seed);
    rig.add_loops(runner);
    Monitor m;
    m.rig = &rig;
    runner.add(m, rt::kMillisecond, 0, -2, "monitor");
    rig.run(runner, 90 * rt::kSecond);
    w = m.w;
    for (int d = 0; d < 3; ++d) {
        const hand_emu::PuckEmu* p = rig.slave_world().hand().hand().puck(d);
        if (p) w.true_max = std::max(w.true_max, p->physics().state().peak_torque / kLever);
    }
    w.done = rig.demo().trials_done() >= 1 && rig.demo().result(0).done ? 1 : 0;
    if (rig.demo().trials_done() >= 1) {
        const world::TrialResult& r = rig.demo().result(0);
        w.precontact = r.abort != control::PreContactAbort::none ? control::to_string(r.abort)
                                                                 : control::to_string(r.precontact);
    }
    return w;
}

std::vector<std::string> split(const char* s) {
    std::vector<std::string> out;
    std::string cur;
    for (; *s; ++s) {
        if (*s == ',') {
            out.push_back(cur);
            cur.clear();
        } else {
            cur += *s;
        }
    }
    if (!cur.empty()) out.push_back(cur);
    return out;
}

constexpr const char* kUsage =
    "usage: bench-cap [--seeds N] [--periods-ms 1,2,5,10] [--objects a,b] [--f-squeeze N] [--verbose]\n"
    "  the largest true, filtered and reported finger force per object and loop period, in lockstep\n"
    "  --seeds N        runner seeds 1..N per object and period (default 3)\n"
    "  --periods-ms L   loop periods in ms, 1..10 (default 1,2,5,10)\n"
    "  --objects L      objects of the objects file (default the four of Exp. 2)\n"
    "  --f-squeeze N    an operator who presses towards N newtons (default: the scripted operator's)\n"
    "  --verbose        every run, not only the worst of the seeds\n";

int bad(const char* what, const char* value) {
    std::fprintf(stderr, "bench-cap: %s '%s'\n%s", what, value, kUsage);
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    if (teleop::answered_help_or_version(argc, argv, "bench-cap", kUsage)) return 0;
    int seeds = 3;
    double f_squeeze = 0;
    bool verbose = false;
    std::vector<std::string> objects{"plush-doll", "ocean-ball", "tennis-ball", "toy-egg"};
    std::vector<int> periods{1, 2, 5, 10};
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--seeds") && i + 1 < argc) {
            seeds = std::atoi(argv[++i]);
            if (seeds < 1) return bad("--seeds wants a count >= 1, not", argv[i]);
        } else if (!std::strcmp(argv[i], "--periods-ms") && i + 1 < argc) {
            periods.clear();
            for (const std::string& p : split(argv[++i])) {
                periods.push_back(std::atoi(p.c_str()));
                if (periods.back() < 1 || periods.back() > 10) return bad("--periods-ms wants periods of 1..10 ms, not", argv[i]);
            }
        } else if (!std::strcmp(argv[i], "--objects") && i + 1 < argc) {
            objects = split(argv[++i]);
        } else if (!std::strcmp(argv[i], "--f-squeeze") && i + 1 < argc) {
            f_squeeze = std::atof(argv[++i]);
            if (!(f_squeeze >= 0.0 && f_squeeze <= 50.0)) return bad("--f-squeeze wants newtons, 0..50, not", argv[i]);
        } else if (!std::strcmp(argv[i], "--verbose")) {
            verbose = true;
        } else {
            return bad("unknown or incomplete option", argv[i]);
        }
    }
    for (const std::string& o : objects) {
        for (int p : periods) {
            Worst worst;
            for (int s = 1; s <= seeds; ++s) {
                std::string err;
                const Worst w = run_one(o, p * 1000, static_cast<unsigned>(s), f_squeeze, &err);
                if (!err.empty()) {
                    std::fprintf(stderr, "bench-cap: %s\n", err.c_str());
                    return 1;
                }
                if (verbose)
                    std::printf("# %s %d ms seed %d: true %.3f N (peak tick %.3f s: seen %.3f N, link %.3f rad/s), "
                                "seen %.3f N, reported %.3f N, true pre-contact %.3f N (%s), done %d\n",
                                o.c_str(), p, s, w.true_max, w.at_t, w.at_seen, w.at_qdot, w.seen_max, w.reported_max,
                                w.true_pc, w.precontact, w.done);
                worst.add(w);
            }
            std::printf("cap_true_max_n.%s.%dms: %.3f\n", o.c_str(), p, worst.true_max);
            std::printf("cap_seen_max_n.%s.%dms: %.3f\n", o.c_str(), p, worst.seen_max);
            std::printf("cap_reported_max_n.%s.%dms: %.3f\n", o.c_str(), p, worst.reported_max);
            std::printf("cap_true_precontact_max_n.%s.%dms: %.3f\n", o.c_str(), p, worst.true_pc);
            if (worst.held > 1) {
                const double n = static_cast<double>(worst.held);
                std::printf("cap_held_ms.%s.%dms: %llu\n", o.c_str(), p, static_cast<unsigned long long>(worst.held));
                std::printf("cap_held_seen_err_mean_n.%s.%dms: %.3f\n", o.c_str(), p, worst.seen_err_sum / n);
                std::printf("cap_held_seen_err_sd_n.%s.%dms: %.3f\n", o.c_str(), p,
                            Worst::sd(worst.seen_err_sum, worst.seen_err_sq, worst.held));
                std::printf("cap_held_reported_err_mean_n.%s.%dms: %.3f\n", o.c_str(), p, worst.rep_err_sum / n);
                std::printf("cap_held_reported_err_sd_n.%s.%dms: %.3f\n", o.c_str(), p,
                            Worst::sd(worst.rep_err_sum, worst.rep_err_sq, worst.held));
            }
            std::printf("cap_trials_done.%s.%dms: %d/%d\n", o.c_str(), p, worst.done, seeds);
            std::fflush(stdout);
        }
    }
    return 0;
}
