// The whole rig in lockstep: the scripted operator runs the paper's Exp. 2 protocol on the four
// objects (pre-contact, K_s, k_p by Eq. 14, three squeezes) over the in-memory link.
#include <cmath>
#include <cstdio>

#include "tests/system/sys_rig.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;
using hand_emu::ObjectId;

static void exp2_four_objects(void**) {
    sys_test::Rig rig;
    const char* control = "[control.contact]\nfilter_window = 20\noff_torque = 0.01\n"
                          "[control.precontact]\ncontact_lost_grace_s = 0.15\n";
    const bool built = rig.build(R"(["plush_doll", "ocean_ball", "tennis_ball", "toy_egg"])", 4, control, control);
    if (!built) std::fprintf(stderr, "build: %s\n", rig.error.c_str());
    assert_true(built);
    const bool done = rig.run(200 * rt::kSecond);
    const app::DemoOperator& op = *rig.master->demo();
    std::printf("operator: %s after %.1f s, %d trials\n", op.phase_name(),
                rt::to_seconds(rig.runner.clock().now()), op.trials_done());
    for (int i = 0; i < op.trials_done(); ++i) {
        const app::TrialResult& r = op.result(i);
        std::printf("trial %d: %s pc=%s abort=%s K_s=%.1f (si %.3f conf %.2f) k_p=%.0f deg/m K_m=%.1f N/m "
                    "squeezes=%d maxF=%.2f N maxFm=%.2f N  %.1f-%.1f s\n",
                    i, r.done ? "done" : "TIMEOUT", control::to_string(r.precontact), control::to_string(r.abort),
                    r.ks_paper, r.ks_si, r.ks_confidence, r.k_p / control::kRadPerDeg, r.k_m, r.squeezes,
                    r.max_finger_force, r.max_f_m, r.t_start, r.t_end);
    }
    assert_true(done);
}

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(exp2_four_objects)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
