#include "tools/bench-link/haptic.hpp"

#include <cstdio>
#include <utility>

#include "rt/world/haptic_delay.hpp"
#include "tests/support/objects_file.hpp"  // the objects file in the source tree, as the suites find it

namespace teleop::bench {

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
    return true;
}

}  // namespace teleop::bench
