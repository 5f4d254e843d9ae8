// The control loops' decisions (control/decisions): the master's mode and anchor, the K_s report's
// meaning, k_p under either mapping, the force feedback's scale, the slave's object serial, the
// K_s latch and what the slave does with its hand.
#include "control/decisions.hpp"
#include "control/hc_estimator.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop::control;

namespace {

MasterStatus all_set() { return MasterStatus{true, true, true, false}; }

PreContactOutput in_state(PreContactState s, bool estimating = false) {
    PreContactOutput pc;
    pc.state = s;
    pc.estimating = estimating;
    return pc;
}

void master_mode_needs_every_condition(void**) {
    assert_true(master_active(all_set()));
    const PreContactOutput idle = in_state(PreContactState::idle);
    assert_true(master_mode(all_set(), idle) == MasterMode::grasp);
    MasterStatus s = all_set();
    s.ready = false;
    assert_true(master_mode(s, idle) == MasterMode::idle);
    s = all_set(); s.homed = false;
    assert_true(master_mode(s, idle) == MasterMode::idle);
    s = all_set(); s.grip_valid = false;
    assert_true(master_mode(s, idle) == MasterMode::idle);
    s = all_set(); s.tripped = true;
    assert_true(master_mode(s, in_state(PreContactState::approach)) == MasterMode::idle);
}

void master_mode_follows_the_precontact_machine(void**) {
    assert_true(master_mode(all_set(), in_state(PreContactState::approach)) == MasterMode::precontact);
    assert_true(master_mode(all_set(), in_state(PreContactState::contact, true)) == MasterMode::precontact);
    assert_true(master_mode(all_set(), in_state(PreContactState::contact, false)) == MasterMode::grasp);
    assert_true(master_mode(all_set(), in_state(PreContactState::kp_set)) == MasterMode::grasp);
    assert_true(master_mode(all_set(), in_state(PreContactState::aborted)) == MasterMode::grasp);
}

void ready_waits_for_a_fresh_report_of_a_live_link(void**) {
    ReadyDecision d = master_ready(false, false, true, false);
    assert_false(d.ready || d.reset_mapper);
    d = master_ready(false, false, true, true);
    assert_true(d.ready && d.reset_mapper);
    d = master_ready(true, false, true, true);  // anchored once per session
    assert_true(d.ready && !d.reset_mapper);
    d = master_ready(true, true, true, true);   // a new session anchors again
    assert_true(d.ready && d.reset_mapper);
    d = master_ready(true, true, true, false);  // ... once its report arrives
    assert_false(d.ready || d.reset_mapper);
    d = master_ready(true, false, false, true);  // link down
    assert_false(d.ready || d.reset_mapper);
}

void decodes_the_reported_stiffness(void**) {
    MappingConfig m;
    ObjectStiffness s = decode_stiffness(0.0, 0.01, 0x07, m);
    assert_false(s.valid);
    assert_int_equal(s.fingers, 0);
    s = decode_stiffness(-1.0, 0.01, 0x07, m);
    assert_false(s.valid);
    s = decode_stiffness(2.5, 0.03, 0x05, m);
    assert_true(s.valid);
    assert_int_equal(s.fingers, 2);
    assert_true(s.ks_si == 2.5);
    assert_true(s.ks_paper == m.ks_to_paper(2.5));
    assert_true(s.rel_std == 0.03);
    assert_int_equal(decode_stiffness(2.5, 0.03, 0xF8, m).fingers, 0);  // only the three finger bits
}

void confidence_only_with_a_reported_ks(void**) {
    EstimatorConfig e;
    assert_true(reported_confidence(0.0, 0.0, e) == 0.0);
    assert_true(reported_confidence(2.0, e.converged_rel_std, e) == 0.5);
    assert_true(reported_confidence(2.0, 0.01, e) == stiffness_confidence(0.01, e.converged_rel_std));
}

void kp_and_force_scale(void**) {
    assert_true(kp_request(true, 3.0, 7.0) == 3.0);
    assert_true(kp_request(false, 3.0, 7.0) == 7.0);
    assert_true(force_feedback_scale(true, false, true, 0.6) == 0.6);
    assert_true(force_feedback_scale(false, false, true, 0.6) == 0.0);
    assert_true(force_feedback_scale(true, true, true, 0.6) == 0.0);
    assert_true(force_feedback_scale(true, false, false, 0.6) == 0.0);
    assert_false(any_contact({false, false, false}));
    assert_true(any_contact({false, true, false}));
}

void a_new_precontact_is_a_new_object(void**) {
    ObjectSerial o;
    assert_false(o.update(true, false));
    assert_false(o.estimating(true));
    assert_true(o.update(true, true));
    assert_int_equal(o.serial, 1);
    assert_true(o.estimating(true));
    assert_false(o.estimating(false));
    assert_false(o.update(true, true));   // the same pre-contact
    assert_false(o.update(false, false)); // a lost link keeps the mode ...
    assert_true(o.precontact);
    assert_false(o.update(true, true));   // ... so it is still the same object
    assert_int_equal(o.serial, 1);
    assert_false(o.update(true, false));
    assert_true(o.update(true, true));
    assert_int_equal(o.serial, 2);
    assert_true(of_object(true, 2, o.serial));
    assert_false(of_object(true, 1, o.serial));
    assert_false(of_object(false, 2, o.serial));
}

void hand_decision_in_priority_order(void**) {
    assert_true(hand_decision(true, true, true, true) == HandDecision::hold_tripped);
    assert_true(hand_decision(false, true, true, true) == HandDecision::hold_fault);
    assert_true(hand_decision(false, false, true, true) == HandDecision::follow);
    assert_true(hand_decision(false, false, true, false) == HandDecision::hold);
    assert_true(hand_decision(false, false, false, true) == HandDecision::hold);
    assert_true(follow_state(true, true) == FollowState::precontact);
    assert_true(follow_state(false, true) == FollowState::grasping);
    assert_true(follow_state(false, false) == FollowState::following);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(master_mode_needs_every_condition),
        cmocka_unit_test(master_mode_follows_the_precontact_machine),
        cmocka_unit_test(ready_waits_for_a_fresh_report_of_a_live_link),
        cmocka_unit_test(decodes_the_reported_stiffness),
        cmocka_unit_test(confidence_only_with_a_reported_ks),
        cmocka_unit_test(kp_and_force_scale),
        cmocka_unit_test(a_new_precontact_is_a_new_object),
        cmocka_unit_test(hand_decision_in_priority_order),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
