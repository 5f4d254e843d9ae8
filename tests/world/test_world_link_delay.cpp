// Both boxes in lockstep over a link that delays every datagram by 10, 25 or 50 ms each way, on
// the product's own config (link.lost_after 20 cycles = 20 ms): one session, never lost, and the
// master ready, so the scripted operator gets past wait-ready. Found by teleop-experiment's delay
// sweep: the master's loss window counted from the hello-ack, before its first report could
// arrive, so at 10 ms or more each way every session was lost and the rig never became ready.
#include <string>

#include "rt/world/lockstep_rig.hpp"
#include "tests/support/objects_file.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;

namespace {

void keeps_one_session(int one_way_ms) {
    world::LockstepRig rig;
    world::RigSpec rs;
    rs.objects_file = test::objects_file();
    std::string err;
    if (!rig.build(rs, &err)) fail_msg("%s", err.c_str());
    link::LinkFaults f;
    f.delay = one_way_ms * rt::kMillisecond;
    rig.wire().set_faults_a_to_b(f);
    rig.wire().set_faults_b_to_a(f);
    rt::LockstepRunner runner(42);
    rig.add_loops(runner);
    runner.run_for(3 * rt::kSecond);  // 3000 ticks: homing takes about 1.3 s of them
    const app::MasterView& m = rig.master().control().view();
    assert_true(m.link_up);
    assert_true(m.ready);
    assert_int_equal(rig.master().link().counters().sessions.load(), 1);
    assert_int_equal(rig.master().link().counters().losses.load(), 0);
    assert_string_not_equal(rig.demo().phase_name(), "wait-ready");
}

void one_way_10ms(void**) { keeps_one_session(10); }
void one_way_25ms(void**) { keeps_one_session(25); }
void one_way_50ms(void**) { keeps_one_session(50); }

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(one_way_10ms),
        cmocka_unit_test(one_way_25ms),
        cmocka_unit_test(one_way_50ms),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
