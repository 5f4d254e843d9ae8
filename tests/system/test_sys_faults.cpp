// The safety invariants of shared/DESIGN.md with both boxes in lockstep and faults on the link:
// on link loss the slave holds its fingers and the master ramps force to zero, and neither
// resumes without a fresh handshake; a lossy, reordering, duplicating, corrupting link still
// runs the pre-contact and the grasp, inside the caps.
#include <cmath>
#include <cstdio>

#include "tests/system/sys_rig.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;

namespace {

// Runs in 1 ms steps until `pred` holds or `limit` passes; true if it held.
template <class P>
bool run_until(sys_test::Rig& rig, rt::Nanos limit, P pred) {
    for (rt::Nanos t = 0; t < limit; t += rt::kMillisecond) {
        rig.runner.run_for(rt::kMillisecond);
        if (pred()) return true;
    }
    return false;
}

}  // namespace

static void link_cut_mid_squeeze(void**) {
    sys_test::Rig rig;
    assert_true(rig.build(R"(["tennis-ball"])", 1));
    const app::DemoOperator& op = *rig.master->demo();
    const app::MasterView& m = rig.master->control().view();
    const app::SlaveView& s = rig.slave->control().view();
    // into the first squeeze, with force felt
    assert_true(run_until(rig, 30 * rt::kSecond, [&] { return std::string(op.phase_name()) == "squeeze-in" && m.f_m > 1.0; }));
    const std::uint64_t epoch = rig.slave->link().epoch();
    const std::array<double, 4> before = s.applied;
    link::LinkFaults cut;
    cut.loss = 1.0;
    rig.wire.set_faults_a_to_b(cut);
    rig.wire.set_faults_b_to_a(cut);

    // lost after 20 cycles (libfranka's rule): the slave holds, the master's force ramps down
    rig.runner.run_for(25 * rt::kMillisecond);
    assert_true(s.state == link::SlaveState::kHolding);
    const std::array<double, 4> held = s.applied;
    for (int i = 0; i < 3; ++i) assert_true(std::fabs(held[static_cast<std::size_t>(i)] - before[static_cast<std::size_t>(i)]) < 0.02);
    rig.runner.run_for(150 * rt::kMillisecond);  // the 100 ms ramp and a margin
    assert_true(m.force_scale == 0.0 && m.f_m == 0.0);
    assert_false(m.link_up);
    for (int i = 0; i < 3; ++i) assert_true(s.applied[static_cast<std::size_t>(i)] == held[static_cast<std::size_t>(i)]);  // nothing moved

    // the wire heals: only a new handshake (a new epoch) brings the link back, from where the hand is
    rig.wire.set_faults_a_to_b({});
    rig.wire.set_faults_b_to_a({});
    assert_true(run_until(rig, 2 * rt::kSecond, [&] { return m.link_up && m.ready; }));
    assert_true(rig.slave->link().epoch() > epoch);
    assert_true(rig.master->link().epoch() > epoch);
    assert_true(m.force_scale < 0.2);  // ramps up again, never jumps
    // and the session goes on to the end of the trial
    assert_true(rig.run(40 * rt::kSecond));
    std::printf("after the cut: trial %s, %d squeezes\n", op.result(0).done ? "done" : "timed out", op.result(0).squeezes);
}

static void lossy_link_keeps_the_caps(void**) {
    sys_test::Rig rig;
    assert_true(rig.build(R"(["ocean-ball", "toy-egg"])", 2));
    link::LinkFaults f;
    f.loss = 0.05;
    f.burst_start = 0.002;
    f.burst_end = 0.3;
    f.reorder = 0.05;
    f.duplicate = 0.05;
    f.corrupt = 0.02;
    f.jitter = 2 * rt::kMillisecond;
    rig.wire.set_faults_a_to_b(f);
    rig.wire.set_faults_b_to_a(f);
    const bool done = rig.run(120 * rt::kSecond);
    const app::DemoOperator& op = *rig.master->demo();
    const link::LinkCounters& c = rig.slave->link().counters();
    std::printf("lossy link: %s, %d trials; slave dropped %llu (unauthenticated %llu), late %llu; sessions %llu\n",
                done ? "done" : "NOT done", op.trials_done(), static_cast<unsigned long long>(c.total_drops()),
                static_cast<unsigned long long>(c.drops(link::DropReason::kUnauthenticated)),
                static_cast<unsigned long long>(c.late.load()), static_cast<unsigned long long>(c.sessions.load()));
    for (int i = 0; i < op.trials_done(); ++i)
        std::printf("  trial %d: %s K_s %.1f k_p %.0f deg/m\n", i, control::to_string(op.result(i).precontact),
                    op.result(i).ks_paper, op.result(i).k_p / control::kRadPerDeg);
    const auto& m = rig.monitor;
    std::printf("  max finger force %.2f N, pre-contact %.2f N true, max F_m %.2f N\n", m.max_finger_force,
                m.max_true_precontact_force, m.max_f_m);
    assert_true(done);
    assert_true(c.drops(link::DropReason::kUnauthenticated) > 0);  // the corruption was caught by the tag
    assert_true(m.max_finger_force < 7.5);
    assert_true(m.max_true_precontact_force < 2.5);
    assert_true(m.max_f_m <= 8.9);
}

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(link_cut_mid_squeeze), cmocka_unit_test(lossy_link_keeps_the_caps)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
