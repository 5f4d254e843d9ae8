// The felt stiffness along the chain (issue 11 §1): the four Exp. 2 objects under the variable
// mapping, K_m per stage (tests/system/felt_probe.hpp) against the formula k_f * k_p * K_s.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "control/kp.hpp"
#include "tests/system/felt_probe.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;

namespace {

// Mean K_m per stage over trial i's squeezes.
void stage_means(const sys_test::FeltProbe& p, int i, double* out) {
    int n = 0;
    for (int s = 0; s < sys_test::kStages; ++s) out[s] = 0.0;
    for (const auto& r : p.rows) {
        if (r.trial != i) continue;
        for (int s = 0; s < sys_test::kStages; ++s) out[s] += r.k_m[s];
        ++n;
    }
    for (int s = 0; s < sys_test::kStages; ++s) out[s] = n ? out[s] / n : 0.0;
}

}  // namespace

// The felt K_m follows the object's K_m along the chain, and the two hard objects are told apart
// at the grip: each object's K_m at the hand is at least 75 % of the ideal chain's (the object at
// the commanded angles), each neighbour change at least half the ideal's. Before the servo lead,
// the compliance compensation and the shorter feedback mean: egg 270 N/m at the hand against 550
// ideal, tennis ball -> egg +0 % against +74 % (seed 1; docs/felt.md).
static void felt_follows_the_chain(void**) {
    sys_test::Rig rig;
    const char* me = std::getenv("FELT_MASTER_EXTRA");
    const char* se = std::getenv("FELT_SLAVE_EXTRA");
    const bool built = rig.build(R"(["plush-doll", "ocean-ball", "tennis-ball", "toy-egg"])", 4, me ? me : "", se ? se : "");
    if (!built) std::fprintf(stderr, "build: %s\n", rig.error.c_str());
    assert_true(built);
    sys_test::FeltProbe probe;
    probe.rig = &rig;
    if (const char* path = std::getenv("FELT_CSV")) {
        probe.csv = std::fopen(path, "w");
        if (probe.csv) std::fprintf(probe.csv, "t,trial,squeeze,z,ideal,link,slave,master,hand,target0,q0\n");
    }
    rig.runner.add(probe, rt::kMillisecond, 0, -3, "felt-probe");
    const bool done = rig.run(200 * rt::kSecond);
    if (probe.csv) std::fclose(probe.csv);
    assert_true(done);
    const world::DemoOperator& op = rig.boxes.demo();
    double km[4][sys_test::kStages];
    std::printf("%-6s %6s %8s", "trial", "k_p", "felt");
    for (const char* n : sys_test::kStageNames) std::printf(" %8s", n);
    std::printf("   (N/m, mean over the squeezes)\n");
    for (int i = 0; i < 4; ++i) {
        stage_means(probe, i, km[i]);
        std::printf("%-6d %6.0f %8.1f", i, op.result(i).k_p / control::kRadPerDeg, op.result(i).k_m);
        for (double v : km[i]) std::printf(" %8.1f", v);
        std::printf("\n");
    }
    for (int i = 1; i < 4; ++i) {
        const double ideal = km[i][0] / km[i - 1][0] - 1.0, hand = km[i][4] / km[i - 1][4] - 1.0;
        std::printf("neighbour %d -> %d: ideal %+.0f%%, hand %+.0f%%\n", i - 1, i, 100 * ideal, 100 * hand);
        assert_true(hand > 0.5 * ideal);
    }
    for (int i = 0; i < 4; ++i) assert_true(km[i][4] > 0.75 * km[i][0]);  // the grip feels the object
}

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(felt_follows_the_chain)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
