#include "tools/teleop-experiment/presentation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rt/lockstep_runner.hpp"
#include "rt/world/lockstep_rig.hpp"

namespace teleop::experiment_tool {

const char* to_string(Mapping m) noexcept { return m == Mapping::variable ? "variable" : "constant"; }

namespace {

// The product's config for this presentation: the mapping as the station would set it (the
// config keys of docs/config.md), the K_s scale biased for the estimator-error sweep.
std::string mapping_toml(const PresentationSpec& s) {
    const control::MappingConfig defaults;
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "[control.mapping]\nmode = \"%s\"\nkp_constant_deg_per_m = %.6g\nalpha_deg_per_m = %.6g\n"
                  "c_deg_per_m = %.6g\nks_paper_per_si = %.9g\nkp_max_deg_per_m = %.6g\n",
                  to_string(s.mapping), s.kp_deg_per_m, s.alpha, s.c, defaults.ks_paper_per_si * s.ks_bias,
                  std::max(defaults.kp_max_deg_per_m, s.kp_deg_per_m));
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
    if (!rig.build(rs, &out.error)) return out;
    if (spec.link_delay_s > 0) {
        link::LinkFaults f;
        f.delay = static_cast<rt::Nanos>(spec.link_delay_s * 1e9);
        rig.wire().set_faults_a_to_b(f);
        rig.wire().set_faults_b_to_a(f);
    }
    rt::LockstepRunner runner(spec.seed * 7919u + 42u);
    const rt::StepLoop w = rig.wire_loop();
    runner.add(*w.step, w.config);
    for (auto& l : rig.slave_loops()) runner.add(*l.step, l.config);
    for (auto& l : rig.master_loops()) runner.add(*l.step, l.config);
    const rt::Nanos limit = 120 * rt::kSecond;
    while (!rig.demo().finished() && runner.clock().now() < limit) runner.run_for(100 * rt::kMillisecond);
    out.sim_s = rt::to_seconds(runner.clock().now());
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
    // per-squeeze duration: the trial's time over its squeezes (the pre-contact counted in)
    const double per = n > 0 ? (r.t_end - r.t_start) / n : 0.0;
    for (int i = 0; i < n; ++i) {
        const world::SqueezeFeel& t = r.felt[static_cast<std::size_t>(i)];
        Squeeze s;
        s.valid = t.valid && t.k_m > 0;
        s.k_m = s.valid ? t.k_m : 0.0;
        s.f_at_d = std::isfinite(t.f_at_d) ? t.f_at_d : 0.0;
        s.k_m_product = r.product[static_cast<std::size_t>(i)].valid ? r.product[static_cast<std::size_t>(i)].k_m : 0.0;
        s.duration_s = per;
        out.squeezes.push_back(s);
    }
    out.done = true;
    return out;
}

}  // namespace teleop::experiment_tool
