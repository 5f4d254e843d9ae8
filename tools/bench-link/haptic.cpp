#include "tools/bench-link/haptic.hpp"

#include <cstdio>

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
