#include "tools/teleop-experiment/presentation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rt/world/lockstep_rig.hpp"

namespace teleop::experiment_tool {

const char* to_string(Mapping m) noexcept { return m == Mapping::variable ? "variable" : "constant"; }

namespace {

// The product's config for this presentation: Eq. (9)'s α and C (docs/config.md) and the K_s
// scale biased for the estimator-error sweep. The condition and Exp. 1's k_p are the trial plan:
// the experimenter's `mapping` and `kp X` commands (docs/experiments-rig.md), not config.
std::string mapping_toml(const PresentationSpec& s) {
    const control::MappingConfig defaults;
    char buf[512];
    std::snprintf(buf, sizeof buf, "[control.mapping]\nalpha_deg_per_m = %.6g\nc_deg_per_m = %.6g\nks_paper_per_si = %.9g\n",
                  s.alpha, s.c, (s.ks_paper_per_si > 0 ? s.ks_paper_per_si : defaults.ks_paper_per_si) * s.ks_bias);
    return buf;
}

}  // namespace

PresentationResult present(const PresentationSpec& spec) {
    SessionRig rig;
    return rig.present(spec);
}

struct SessionRig::Rig {
    world::LockstepRig rig;
    std::unique_ptr<rt::LockstepRunner> runner;
};

SessionRig::SessionRig() = default;
SessionRig::~SessionRig() = default;

bool SessionRig::start(const PresentationSpec& spec, std::string* error) {
    rig_ = std::make_unique<Rig>();
    next_trial_ = 0;
    ++built_;
    world::RigSpec rs;
    rs.objects = "[\"" + spec.object + "\"]";  // the first placement; later ones are swaps
    rs.objects_file = spec.objects_file;
    rs.trials = world::kMaxTrials;
    rs.seed = spec.seed;
    rs.master_extra = mapping_toml(spec);
    rs.slave_extra = mapping_toml(spec);
    rs.demo.trials = world::kMaxTrials;
    if (!rig_->rig.build(rs, error)) {
        rig_.reset();
        return false;
    }
    if (spec.link_delay_s > 0) {
        link::LinkFaults f;
        f.delay = static_cast<rt::Nanos>(spec.link_delay_s * 1e9);
        rig_->rig.wire().set_faults_a_to_b(f);
        rig_->rig.wire().set_faults_b_to_a(f);
    }
    rig_->runner = std::make_unique<rt::LockstepRunner>(spec.seed * 7919u + 42u);
    rig_->rig.add_loops(*rig_->runner);
    return true;
}

PresentationResult SessionRig::present(const PresentationSpec& spec) {
    PresentationResult out;
    const bool fresh = !rig_ || next_trial_ >= world::kMaxTrials;
    if (fresh && !start(spec, &out.error)) return out;
    world::LockstepRig& rig = rig_->rig;
    world::DemoOperator& op = rig.demo();
    const int trial = next_trial_++;
    world::TrialPlan plan = spec.mapping == Mapping::variable ? world::TrialPlan{world::Condition::kVariable, 0.0}
                                                              : world::TrialPlan{world::Condition::kConstant, spec.kp_deg_per_m};
    plan.squeezes = std::clamp(spec.squeezes, 1, world::kMaxSqueezes);
    if (!op.set_plan(trial, plan)) {
        out.error = "trial " + std::to_string(trial) + " had started before its plan was set";
        rig_.reset();
        return out;
    }
    if (!fresh && !rig.slave_world().swap_object(spec.object.c_str())) {
        out.error = "the objects file has no object \"" + spec.object + "\"";
        return out;
    }
    // Until this trial is over (the operator gives up on its own after timeout_s); the next
    // trial starts at least 0.2 s after, so 10 ms chunks leave the next plan and swap in time.
    const world::RigRunStats st = rig.run(*rig_->runner, 60 * rt::kSecond, [](int, world::DemoOperator&) {}, 10 * rt::kMillisecond,
                                          trial + 1);
    out.sim_s = st.simulated_s;
    out.cpu_s = st.cpu_s;
    if (op.trials_done() <= trial) {
        out.error = std::string("the scripted operator did not finish (") + op.phase_name() + ")";
        rig_.reset();
        return out;
    }
    const world::TrialResult& r = op.result(trial);
    out.kp_deg_per_m = r.k_p / control::kRadPerDeg;
    out.ks_paper = r.ks_paper;
    if (!r.done) {
        out.error = "trial timed out";
        rig_.reset();  // a fresh rig for the next presentation: nothing carried over
        return out;
    }
    const int n = std::min(r.squeezes, world::kMaxSqueezes);
    for (int i = 0; i < n; ++i) {
        const world::SqueezeFeel& t = r.felt[static_cast<std::size_t>(i)];
        Squeeze s;
        s.valid = t.valid && t.k_m > 0;
        s.k_m = s.valid ? t.k_m : 0.0;
        s.f_at_d = std::isfinite(t.f_at_d) ? t.f_at_d : 0.0;
        s.k_m_product = r.product[static_cast<std::size_t>(i)].valid ? r.product[static_cast<std::size_t>(i)].k_m : 0.0;
        s.duration_s = r.squeeze_s[static_cast<std::size_t>(i)];
        out.squeezes.push_back(s);
    }
    out.done = true;
    return out;
}

}  // namespace teleop::experiment_tool
