// The link's life events as rate-limited log lines (EventReporter), on both boxes: session up,
// lost with its cause, resumed, safe state entered and left.
#include "tests/support/cmocka.hpp"

#include <string>

#include "ipc/link/drop_log.hpp"
#include "ipc/link/event_log.hpp"
#include "tests/ipc/link/harness.hpp"

using namespace teleop;
using namespace teleop::link;
using namespace teleop::link::test;

namespace {

bool has(const std::vector<std::string>& lines, const std::string& what) {
    for (const std::string& l : lines)
        if (l.find(what) != std::string::npos) return true;
    return false;
}


}  // namespace

static void both_boxes_log_up_lost_resumed(void**) {
    Rig r;
    EventReporter ml, sl;
    r.run(10);
    auto m = ml.poll(r.master.counters(), r.now);
    auto s = sl.poll(r.slave.counters(), r.now);
    assert_true(has(m, "link: session up (epoch 1, peer 10.0.0.2:5002)"));
    assert_true(has(s, "link: session up (epoch 1, peer 10.0.0.1:5001)"));
    assert_true(has(s, "safe state left"));

    r.cut(true);  // the master killed, as far as the slave can tell
    r.run(30);
    s = sl.poll(r.slave.counters(), r.now + rt::kSecond);
    m = ml.poll(r.master.counters(), r.now + rt::kSecond);
    assert_true(has(s, "link: lost (timeout: no fresh packet from 10.0.0.1:5001"));
    assert_true(has(s, "link: safe state entered"));
    assert_true(has(m, "link: lost (timeout"));

    r.cut(false);
    r.run(30);
    s = sl.poll(r.slave.counters(), r.now + 2 * rt::kSecond);
    assert_true(has(s, "link: resumed: session up (epoch 2, peer 10.0.0.1:5001)"));
    assert_true(has(s, "safe state left"));
    // and teleopd's one log hook, the drop reporter, carries them as well
    DropReporter drops;
    assert_true(has(drops.poll(r.slave.counters(), 0), "link: resumed: session up (epoch 2"));
    assert_true(sl.poll(r.slave.counters(), r.now + 3 * rt::kSecond).empty());  // nothing new
}

static void gap_is_its_own_cause_and_lines_are_rate_limited(void**) {
    Rig r;
    EventReporter ml;
    r.run(10);
    (void)ml.poll(r.master.counters(), 0);
    for (int k = 0; k < 3; ++k) {  // three freezes of the master within one second of log time
        r.now += 100 * rt::kMillisecond;
        r.run(30);
    }
    auto m = ml.poll(r.master.counters(), rt::kSecond / 2);
    assert_int_equal(r.master.counters().losses_gap.load(), 3);
    assert_true(has(m, "link: lost (gap: this box did not poll"));
    assert_true(has(m, "(3 times)"));
    r.now += 100 * rt::kMillisecond;
    r.run(30);
    m = ml.poll(r.master.counters(), rt::kSecond + rt::kSecond / 5);
    assert_false(has(m, "link: lost (gap"));  // 0.7 s after the last gap line: within the period
    m = ml.poll(r.master.counters(), 2 * rt::kSecond);
    assert_true(has(m, "link: lost (gap"));
    assert_false(has(m, "times)"));  // the one since the last line
}

// The master's side of a peer that never answers (down, unreachable, or another key: the slave
// drops those hellos as unauthenticated, and only the slave's log said so): one line per window.
static void master_logs_an_unanswered_handshake(void**) {
    Rig r;
    EventReporter ml, sl;
    r.cut(true);
    assert_true(ml.poll(r.master.counters(), 0).empty());
    (void)sl.poll(r.slave.counters(), 0);
    r.run(200);
    assert_false(has(ml.poll(r.master.counters(), EventReporter::kNoAnswerWindow / 2), "handshake unanswered"));
    auto m = ml.poll(r.master.counters(), EventReporter::kNoAnswerWindow);
    assert_true(has(m, "link: handshake unanswered: "));
    assert_true(has(m, "hellos to 10.0.0.2:5002 in 5 s, no session"));
    assert_false(has(sl.poll(r.slave.counters(), EventReporter::kNoAnswerWindow), "handshake unanswered"));
    // rate-limited: nothing new before the next window, and an answered handshake ends it
    assert_false(has(ml.poll(r.master.counters(), EventReporter::kNoAnswerWindow + rt::kSecond), "unanswered"));
    r.cut(false);
    r.run(30);
    (void)ml.poll(r.master.counters(), 2 * EventReporter::kNoAnswerWindow);
    r.run(30);
    assert_false(has(ml.poll(r.master.counters(), 4 * EventReporter::kNoAnswerWindow), "unanswered"));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(both_boxes_log_up_lost_resumed),
        cmocka_unit_test(gap_is_its_own_cause_and_lines_are_rate_limited),
        cmocka_unit_test(master_logs_an_unanswered_handshake),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
