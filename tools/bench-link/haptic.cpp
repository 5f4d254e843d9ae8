#include "tools/bench-link/haptic.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <vector>
#include <utility>

#include "rt/lockstep_runner.hpp"
#include "rt/world/haptic_delay.hpp"
#include "tests/support/objects_file.hpp"  // the objects file in the source tree, as the suites find it

namespace teleop::bench {
namespace {

double pct(std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

// The lineage of every force over the real-time run's scenario (the tennis ball, one trial), in
// lockstep: what the loops' order and the CAN schedule give without a scheduler, to set beside
// haptic_delay_ms_*_realtime (same filter: a lineage, the link up, a finger touching).
void print_lineage_lockstep_run(std::uint64_t runner_seed) {
    world::RigSpec spec;
    spec.objects_file = test::objects_file();
    world::LockstepRig rig;
    std::string err;
    if (!rig.build(spec, &err)) {
        std::fprintf(stderr, "bench-link: haptic lineage run: %s\n", err.c_str());
        return;
    }
    rt::LockstepRunner runner(runner_seed);
    rig.add_loops(runner);
    const rt::Nanos period = app::tick_period(config::RtSettings{});
    std::vector<double> total;
    std::array<double, 6> sum{};
    for (int k = 0; k < 30'000 && !rig.demo().finished(); ++k) {
        runner.run_for(period);
        const app::MasterView& v = rig.master().control().view();
        const app::HapticLineage& l = rig.master().falcon_io().lineage();
        if (l.grip != 0 && v.link_up && (v.contact[0] || v.contact[1] || v.contact[2]))
        {
            total.push_back(1e-6 * static_cast<double>(l.total));
            const rt::Nanos st[] = {l.master_control, l.link, l.slave_control, l.can, l.slave_report, l.master_force};
            for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += 1e-6 * static_cast<double>(st[i]);
        }
    }
    std::printf("haptic_lineage_samples_lockstep: %zu\n", total.size());
    std::printf("haptic_lineage_ms_p50_lockstep: %.3f\n", pct(total, 0.5));
    std::printf("haptic_lineage_ms_p99_lockstep: %.3f\n", pct(total, 0.99));
    std::printf("haptic_lineage_ms_max_lockstep: %.3f\n", pct(total, 1.0));
    const char* names[] = {"master_control", "link", "slave_control", "can", "slave_report", "master_force"};
    for (std::size_t i = 0; i < sum.size(); ++i)
        std::printf("haptic_lineage_stage_%s_ms_mean_lockstep: %.3f\n", names[i],
                    total.empty() ? 0.0 : sum[i] / static_cast<double>(total.size()));
}

}  // namespace

bool print_haptic_delay_lockstep(std::uint64_t runner_seed) {
    world::HapticDelaySpec spec;
    spec.rig.objects_file = test::objects_file();
    spec.runner_seed = runner_seed;
    const world::HapticDelayResult r = world::measure_haptic_delay(spec);
    if (!r.ok) {
        std::fprintf(stderr, "bench-link: haptic delay: %s\n", r.error.c_str());
        return false;
    }
    std::printf("haptic_delay_ticks_lockstep: %d\n", r.delay_ticks);
    std::printf("haptic_delay_ms_lockstep: %.1f\n", r.delay_ms());
    // the lineage the running system carries, for the force that first changed: it names the
    // newest grip sample in that force, the twins' figure the first changed one (test_sys_haptic_delay)
    std::printf("haptic_lineage_ticks_lockstep: %d\n", r.lineage_ticks);
    std::printf("haptic_lineage_grip_tick_lockstep: %d\n", r.lineage_grip_tick);
    const app::HapticLineage& l = r.lineage;
    const std::pair<const char*, rt::Nanos> stages[] = {{"master_control", l.master_control}, {"link", l.link},
                                                        {"slave_control", l.slave_control}, {"can", l.can},
                                                        {"slave_report", l.slave_report}, {"master_force", l.master_force}};
    for (const auto& [name, ns] : stages) std::printf("haptic_lineage_stage_%s_ms_lockstep: %.1f\n", name, 1e-6 * static_cast<double>(ns));
    // each stage: the tick (after the hand stepped the grip) its output first changed, and its
    // share, the ticks since the stage before it (the grip sample's: the mechanism's and the
    // encoders', the world's share, not in the delay)
    int prev = 0;
    for (int s = 0; s < world::kHapticStages; ++s) {
        const int t = r.first[static_cast<std::size_t>(s)];
        std::printf("haptic_stage_%s_tick: %d\n", world::to_string(static_cast<world::HapticStage>(s)), t);
        std::printf("haptic_stage_%s_share_ticks: %d\n", world::to_string(static_cast<world::HapticStage>(s)), t - prev);
        prev = t;
    }
    print_lineage_lockstep_run(runner_seed);
    return true;
}

}  // namespace teleop::bench
