// The haptic loop's end-to-end delay in lockstep (issue 16 §1, rt/world/haptic_delay.hpp): a step
// of the grip while F1-F3 squeeze the tennis ball, in one of two otherwise identical rigs; the
// tick each stage first differs is exact and deterministic (virtual time, bit-identical twins),
// so the suite asserts it tick for tick. docs/performance.md explains each stage's share.
#include <cstdio>

#include "rt/world/haptic_delay.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/objects_file.hpp"

using namespace teleop;
using world::HapticStage;

namespace {

world::HapticDelayResult measure(std::uint64_t runner_seed) {
    world::HapticDelaySpec spec;
    spec.rig.objects_file = test::objects_file();
    spec.runner_seed = runner_seed;
    const world::HapticDelayResult r = world::measure_haptic_delay(spec);
    if (!r.ok) std::fprintf(stderr, "haptic delay: %s\n", r.error.c_str());
    std::printf("seed %llu: step at %.3f s, delay %d ticks:", static_cast<unsigned long long>(runner_seed),
                rt::to_seconds(r.step_at), r.delay_ticks);
    for (int s = 0; s < world::kHapticStages; ++s)
        std::printf(" %s=%d", world::to_string(static_cast<HapticStage>(s)), r.first[static_cast<std::size_t>(s)]);
    std::printf("\n");
    return r;
}

int at(const world::HapticDelayResult& r, HapticStage s) { return r.first[static_cast<std::size_t>(s)]; }

}  // namespace

// Each stage reads its input in the same millisecond it was produced where the loops' order
// allows; the hand's CAN schedule (docs/can-schedule.md) sets the rest. The hand's set-points
// leave in the ms slave control produced them (hand-io's second release, after slave control):
// the finger moves as the world advances to the next tick. Before that cut: delay 5 (seed 42).
static void delay_in_ticks_is_exact(void**) {
    const world::HapticDelayResult r = measure(42);
    assert_true(r.ok);
    assert_int_equal(at(r, HapticStage::kGripSample), 6);
    assert_int_equal(at(r, HapticStage::kMasterCommand), 6);
    assert_int_equal(at(r, HapticStage::kSlaveCommand), 6);
    assert_int_equal(at(r, HapticStage::kSlaveSetpoint), 6);
    assert_int_equal(at(r, HapticStage::kFingerAngle), 7);
    assert_int_equal(at(r, HapticStage::kHandSample), 8);
    assert_int_equal(at(r, HapticStage::kMasterForce), 9);
    assert_int_equal(r.delay_ticks, 4);
}

// The set-point reaches the finger one tick after slave control produced it, whatever the seed
// (it took two before the cut: the hand-io loop sent it at its next release).
static void setpoint_moves_the_finger_the_next_tick(void**) {
    for (const std::uint64_t seed : {1ULL, 7ULL, 42ULL}) {
        const world::HapticDelayResult r = measure(seed);
        assert_true(r.ok);
        assert_int_equal(at(r, HapticStage::kFingerAngle), at(r, HapticStage::kSlaveSetpoint) + 1);
    }
}

// The same twins measured again give the same ticks, for another equal-priority order too.
static void delay_is_deterministic(void**) {
    for (const std::uint64_t seed : {42ULL, 7ULL}) {
        const world::HapticDelayResult a = measure(seed), b = measure(seed);
        assert_true(a.ok && b.ok);
        for (std::size_t s = 0; s < a.first.size(); ++s) assert_int_equal(a.first[s], b.first[s]);
    }
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(delay_in_ticks_is_exact),
        cmocka_unit_test(setpoint_moves_the_finger_the_next_tick),
        cmocka_unit_test(delay_is_deterministic),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
