// The safety invariants of shared/DESIGN.md with both boxes in lockstep and faults on the link:
// on link loss the slave holds its fingers and the master ramps force to zero, and neither
// resumes without a fresh handshake; a lossy, reordering, duplicating, corrupting link still
// runs the pre-contact and the grasp, inside the caps; a box frozen for 2 s (SIGSTOP) is lost at
// its first poll after the freeze and renders nothing stale.
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "tests/system/sys_rig.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;
using sys_test::run_until;

namespace {

// Both boxes on one lockstep runner, with one box's loops behind a switch: frozen, they do not
// run at all (as under SIGSTOP), while the other box, the wire and the emulated devices' time go on.
struct FreezeRig {
    struct Freezable final : rt::Step {
        rt::Step* inner = nullptr;
        const bool* frozen = nullptr;
        void step(rt::Nanos now) noexcept override {
            if (!*frozen) inner->step(now);
        }
    };
    world::LockstepRig boxes;
    rt::LockstepRunner runner{42};
    std::vector<std::unique_ptr<Freezable>> wrapped;
    bool master_frozen = false, slave_frozen = false;
    std::string error;

    bool build() {
        world::RigSpec spec;
        spec.seed = 1;
        spec.objects = R"(["tennis-ball"])";
        spec.objects_file = test::objects_file();
        spec.trials = 1;
        if (!boxes.build(spec, &error)) return false;
        const rt::StepLoop w = boxes.wire_loop();
        runner.add(*w.step, w.config);
        add(boxes.slave_loops(), &slave_frozen);
        add(boxes.master_loops(), &master_frozen);
        return true;
    }
    void add(const std::vector<rt::StepLoop>& loops, const bool* frozen) {
        for (const rt::StepLoop& l : loops) {
            wrapped.push_back(std::make_unique<Freezable>());
            wrapped.back()->inner = l.step;
            wrapped.back()->frozen = frozen;
            runner.add(*wrapped.back(), l.config);
        }
    }
    // The force the emulated Falcon was last commanded (what it actually received over USB).
    double falcon_command_n() {
        const auto& d = boxes.master_world().device();
        return d.force_for(d.last_command().motor).norm();
    }
};

}  // namespace

static void link_cut_mid_squeeze(void**) {
    sys_test::Rig rig;
    assert_true(rig.build(R"(["tennis-ball"])", 1));
    const world::DemoOperator& op = rig.boxes.demo();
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
    const world::DemoOperator& op = rig.boxes.demo();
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

// SIGSTOP of the master for 2 s mid-squeeze, then SIGCONT: the first poll after the freeze says
// lost (the gap alone), and every command the Falcon receives from then on is zero force until a
// new session brings a current report; the slave, which kept running, held its fingers.
static void frozen_master_renders_nothing_stale(void**) {
    FreezeRig rig;
    assert_true(rig.build());
    app::MasterApp& master = rig.boxes.master();
    const app::MasterView& m = master.control().view();
    const app::SlaveView& s = rig.boxes.slave().control().view();
    const world::DemoOperator& op = rig.boxes.demo();
    bool felt = false;
    for (int t = 0; t < 30000 && !felt; ++t) {
        rig.runner.run_for(rt::kMillisecond);
        felt = std::string(op.phase_name()) == "squeeze-in" && m.f_m > 1.0 && rig.falcon_command_n() > 1.0;
    }
    assert_true(felt);
    const std::uint64_t epoch = master.link().epoch();
    const double held = rig.falcon_command_n();
    rig.master_frozen = true;
    rig.runner.run_for(2 * rt::kSecond);
    assert_true(s.state == link::SlaveState::kHolding);  // the slave noticed, and holds
    rig.master_frozen = false;

    rig.runner.run_for(rt::kMillisecond);  // the first tick after the freeze
    assert_int_equal(master.link().decision().state, link::LinkState::kLost);
    assert_int_equal(master.link().counters().losses_gap.load(), 1);
    assert_false(m.link_up);
    assert_true(m.f_m == 0.0);
    int ticks = 0, nonzero_stale = 0;
    for (; ticks < 2000; ++ticks) {
        const link::SafetyDecision& d = master.link().decision();
        if (d.peer_current && master.link().epoch() > epoch) break;  // a new session's fresh report
        // Tick 0 delivers the USB command already in flight when the box froze (rendered from a
        // report of before the freeze); every command rendered after the freeze must be zero.
        if (ticks == 0) std::printf("frozen master: held %.3f N, in flight %.3f N\n", held, rig.falcon_command_n());
        else if (rig.falcon_command_n() != 0.0) ++nonzero_stale;
        rig.runner.run_for(rt::kMillisecond);
    }
    std::printf("frozen master: %d ticks from the resume to a current report of session %llu, %d with force\n", ticks,
                static_cast<unsigned long long>(master.link().epoch()), nonzero_stale);
    assert_int_equal(nonzero_stale, 0);
    assert_true(ticks < 2000);  // and it reconnects
}

// SIGSTOP of the slave for 2 s: its first poll after the freeze says lost and applies none of the
// commands that waited in its socket; the hand's set-points do not move until a new session.
static void frozen_slave_applies_nothing_stale(void**) {
    FreezeRig rig;
    assert_true(rig.build());
    const app::MasterView& m = rig.boxes.master().control().view();
    const app::SlaveView& s = rig.boxes.slave().control().view();
    const world::DemoOperator& op = rig.boxes.demo();
    bool felt = false;
    for (int t = 0; t < 30000 && !felt; ++t) {
        rig.runner.run_for(rt::kMillisecond);
        felt = std::string(op.phase_name()) == "squeeze-in" && m.f_m > 1.0;
    }
    assert_true(felt);
    const std::uint64_t epoch = rig.boxes.slave().link().epoch();
    const std::array<double, 4> before = s.applied;
    rig.slave_frozen = true;
    rig.runner.run_for(2 * rt::kSecond);
    assert_false(m.link_up);
    assert_true(m.f_m == 0.0);
    rig.slave_frozen = false;
    rig.runner.run_for(rt::kMillisecond);
    assert_int_equal(rig.boxes.slave().link().decision().state, link::LinkState::kLost);
    assert_int_equal(rig.boxes.slave().link().counters().losses_gap.load(), 1);
    int moved = 0;
    for (int t = 0; t < 2000 && rig.boxes.slave().link().epoch() == epoch; ++t) {
        for (int i = 0; i < 3; ++i) moved += s.applied[static_cast<std::size_t>(i)] != before[static_cast<std::size_t>(i)];
        rig.runner.run_for(rt::kMillisecond);
    }
    assert_int_equal(moved, 0);
    assert_true(rig.boxes.slave().link().epoch() > epoch);
}

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(link_cut_mid_squeeze), cmocka_unit_test(lossy_link_keeps_the_caps),
                                       cmocka_unit_test(frozen_master_renders_nothing_stale),
                                       cmocka_unit_test(frozen_slave_applies_nothing_stale)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
