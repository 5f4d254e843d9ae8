// After start-up nothing in the control loops allocates: the REAL steps (the master's and the
// slave's link loops, the slave's estimator loop) through a whole Exp. 2 trial on the tennis ball
// in the lockstep rig — pre-contact, first touches, the estimate, k_p by
// Eq. (14), three squeezes — each step's allocations counted (tests/support/alloc_counter).
#include <cstdio>

#include "tests/system/control_steps.hpp"
#include "tests/support/alloc_interpose.hpp"  // after the system headers: it defines malloc
#include "tests/support/cmocka.hpp"  // last: its fail() macro

using namespace teleop;

namespace {

void control_steps_do_not_allocate(void**) {
    const char* why = nullptr;
    const bool counting = test::alloc_counter_start(&why);
    if (!counting) std::fprintf(stderr, "alloc counter: %s\n", why);
    assert_true(counting);
    sys_test::ControlSteps rig;
    world::RigSpec spec;
    spec.objects = R"(["tennis-ball"])";
    std::string error;
    const bool built = rig.build(spec, &error);
    if (!built) std::fprintf(stderr, "build: %s\n", error.c_str());
    assert_true(built);
    for (int i = 0; i < 300 && !rig.boxes().demo().finished(); ++i) rig.run_for(100 * rt::kMillisecond);
    const world::DemoOperator& op = rig.boxes().demo();
    for (std::size_t i = 0; i < rig.timed().size(); ++i)
        std::printf("%s: %llu calls, %.0f ns each, %llu allocations\n", sys_test::ControlSteps::kNames[i],
                    static_cast<unsigned long long>(rig.timed()[i].calls),
                    rig.timed()[i].ns / static_cast<double>(rig.timed()[i].calls),
                    static_cast<unsigned long long>(rig.timed()[i].allocations));
    assert_true(op.finished());
    assert_int_equal(op.trials_done(), 1);
    assert_true(op.result(0).precontact == control::PreContactState::kp_set);  // the estimate path ran
    assert_true(op.result(0).squeezes == 3);
    assert_true(rig.ticks() > 5000);
    assert_int_equal(rig.allocations(), 0);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(control_steps_do_not_allocate)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
