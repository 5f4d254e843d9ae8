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
    std::printf("; lineage %d ticks (grip tick %d; set-points on the %s tick, seq %llu named, %llu first changed)\n",
                r.lineage_ticks, r.lineage_grip_tick, r.setpoint_even ? "even" : "odd",
                static_cast<unsigned long long>(r.named_seq), static_cast<unsigned long long>(r.step_seq));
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

// The lineage the running system carries (no twin: the grip sample's stamp rides the command, the
// set-points, the strain reading that answers them, the report and the force) against the twins
// for the same seeds: it names the grip sample the link's sequence numbers and the hand's CAN
// parity say the first changed force answers (HapticDelayResult::named_seq), which is the twins'
// first-differing grip sample or one or two ticks later (the slave took the next command at once;
// the step's set-points left on an odd tick); the delays differ by exactly that (docs/
// performance.md §1). Its stages sum to it. Fails on the tree before the lineage: it has none.
static void lineage_relates_exactly_to_the_twin_figure(void**) {
    int later = 0;
    for (const std::uint64_t seed : {1ULL, 2ULL, 3ULL, 4ULL, 7ULL, 42ULL}) {
        const world::HapticDelayResult r = measure(seed);
        assert_true(r.ok);
        assert_true(r.step_seq > 0 && r.named_seq >= r.step_seq && r.named_seq <= r.step_seq + 2);
        const int newer = static_cast<int>(r.named_seq - r.step_seq);
        assert_int_equal(r.lineage_grip_tick, at(r, HapticStage::kGripSample) + newer);
        assert_int_equal(r.lineage_ticks, r.delay_ticks - newer);
        if (newer > 0) ++later;
        const app::HapticLineage& l = r.lineage;
        assert_int_equal(l.master_control + l.link + l.slave_control + l.can + l.slave_report + l.master_force, l.total);
        assert_true(l.can >= 0 && l.link >= 0 && l.master_force > 0);
    }
    assert_true(later > 0);  // these seeds include orders where the lineage names a later sample
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(delay_in_ticks_is_exact),
        cmocka_unit_test(setpoint_moves_the_finger_the_next_tick),
        cmocka_unit_test(delay_is_deterministic),
        cmocka_unit_test(lineage_relates_exactly_to_the_twin_figure),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
