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
                  s.alpha, s.c, defaults.ks_paper_per_si * s.ks_bias);
    return buf;
}

}  // namespace

PresentationResult present(const PresentationSpec& spec) {
    PresentationResult out;
    world::LockstepRig rig;
    world::RigSpec rs;
    rs.objects = "[\"" + spec.object + "\"]";
    rs.objects_file = spec.objects_file;
    rs.trials = 1;
    rs.seed = spec.seed;
    rs.master_extra = mapping_toml(spec);
    rs.slave_extra = mapping_toml(spec);
    rs.demo.trials = 1;
    rs.demo.squeezes = std::clamp(spec.squeezes, 1, world::kMaxSqueezes);
    rs.demo.plan[0] = spec.mapping == Mapping::variable ? world::TrialPlan{world::Condition::kVariable, 0.0}
                                                        : world::TrialPlan{world::Condition::kConstant, spec.kp_deg_per_m};
    if (!rig.build(rs, &out.error)) return out;
    if (spec.link_delay_s > 0) {
        link::LinkFaults f;
        f.delay = static_cast<rt::Nanos>(spec.link_delay_s * 1e9);
        rig.wire().set_faults_a_to_b(f);
        rig.wire().set_faults_b_to_a(f);
    }
    rt::LockstepRunner runner(spec.seed * 7919u + 42u);
    rig.add_loops(runner);
    const world::RigRunStats st = rig.run(runner, 60 * rt::kSecond, {}, 100 * rt::kMillisecond);
    out.sim_s = st.simulated_s;
    out.cpu_s = st.cpu_s;
    const world::DemoOperator& op = rig.demo();
    if (!op.finished() || op.trials_done() < 1) {
        out.error = std::string("the scripted operator did not finish (") + op.phase_name() + ")";
        return out;
    }
    const world::TrialResult& r = op.result(0);
    out.kp_deg_per_m = r.k_p / control::kRadPerDeg;
    out.ks_paper = r.ks_paper;
    if (!r.done) {
        out.error = "trial timed out";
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
