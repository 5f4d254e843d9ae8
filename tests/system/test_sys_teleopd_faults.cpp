// Faults on one teleopd box: frozen (SIGSTOP/SIGCONT), a second instance on the same devices, its
// telemetry segment truncated under it.
#include <cstring>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "tests/system/teleopd_run.hpp"
#include "tests/support/ports.hpp"
#include "tests/support/wait.hpp"

using namespace teleop;
using namespace sys_test;

// SIGSTOP for 1 s, then SIGCONT: the supervisor, frozen with the loops, still sees the gap and
// trips (safe state, exit 6) with a line naming the loop and the stall's length.
static void a_frozen_box_trips_the_supervisor(void**) {
    Scratch s;
    const std::string seg = "stl-" + std::to_string(getpid());
    const std::string cfg = lone_slave(s, "slave.toml", 47940, seg, "stall_trip_ms = 300\n");
    tools::Child c = start_box(s, "slave", cfg);
    assert_true(wait_for_ticks(seg, 500, c));
    tools::signal(c, SIGSTOP);
    std::this_thread::sleep_for(std::chrono::seconds(1));  // the fault itself: a 1 s freeze
    tools::signal(c, SIGCONT);
    bool exited = false;
    const std::string out = output_at_exit(s, "slave", c, &exited);
    assert_true(exited);
    assert_int_equal(c.status, teleopd::kTripped);
    assert_non_null(strstr(out.c_str(), "stalled for"));
    assert_non_null(strstr(out.c_str(), "(rt.stall_trip_ms = 300): safe state, stopping"));
    assert_non_null(strstr(out.c_str(), "hand: max finger force"));  // the safe shutdown ran to its summary
    // the trip reached main() through the chores loop (rt.telemetry: priority 0 = SCHED_OTHER)
    assert_non_null(strstr(out.c_str(), "loop chores       prio  0:"));
}

// A second slave with another port but the same devices (CAN log, telemetry name) stops before it
// touches anything, naming the first one's pid; the first one's CAN log and segment are unharmed
// byte for byte and its hand was started once (the log's enumeration frame "001#05" once).
static void a_second_instance_never_harms_the_running_one(void**) {
    Scratch s;
    const std::string seg = "dup-" + std::to_string(getpid());
    const std::string can = "[can]\nlog_file = \"can.log\"\n";
    const std::string first = lone_slave(s, "first.toml", 47950, seg, "", can);
    const std::string second = lone_slave(s, "second.toml", 47960, seg, "", can);
    tools::Child a = start_box(s, "first", first, 60);
    assert_true(wait_for_ticks(seg, 300, a));
    std::string log_before;
    for (int i = 0; i < 200 && count(log_before = s.read("can.log"), " 001#05\n") == 0; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    assert_int_equal(count(log_before, " 001#05\n"), 1);
    const std::string seg_before = segment_bytes(seg);
    assert_true(seg_before.size() >= sizeof(ipc::layout::SegmentHeader));

    std::string out;
    const int code = run_teleopd(s, {"--config", second, "--duration", "20"}, &out);
    std::printf("second:\n%s", out.c_str());
    assert_int_equal(code, teleopd::kInUse);
    assert_non_null(strstr(out.c_str(), ("in use by pid " + std::to_string(a.pid)).c_str()));

    assert_false(tools::wait_for(a, 0));  // the first is still running
    const std::string log_after = s.read("can.log");
    assert_true(log_after.size() >= log_before.size());
    assert_true(log_after.compare(0, log_before.size(), log_before) == 0);
    assert_true(log_after.find('\0') == std::string::npos);
    assert_int_equal(count(log_after, " 001#05\n"), 1);
    const std::string seg_after = segment_bytes(seg);
    const auto* h = reinterpret_cast<const ipc::layout::SegmentHeader*>(seg_before.data());
    assert_true(seg_after.size() == seg_before.size());
    assert_memory_equal(seg_after.data(), seg_before.data(), h->header_bytes);  // header and layout
    assert_int_equal(h->writer_pid, a.pid);
    assert_true(wait_for_ticks(seg, 1500, a));  // and its loops carry on

    tools::signal(a, SIGINT);
    assert_true(tools::wait_for(a, 10));
    assert_int_equal(a.status, 0);
}

// `truncate -s 0` of the live segment: the slave is not killed by SIGBUS; it says what happened,
// runs its safe shutdown (to its summary) and exits 8.
static void a_truncated_segment_stops_the_slave_safely(void**) {
    Scratch s;
    const std::string seg = "trn-" + std::to_string(getpid());
    const std::string cfg = lone_slave(s, "slave.toml", 47990, seg);
    tools::Child c = start_box(s, "slave", cfg);
    assert_true(wait_for_ticks(seg, 300, c));
    assert_int_equal(truncate(ipc::segment_path(seg).c_str(), 0), 0);
    bool exited = false;
    const std::string out = output_at_exit(s, "slave", c, &exited);
    assert_true(exited);
    assert_int_equal(c.status, teleopd::kTelemetry);
    assert_non_null(strstr(out.c_str(), "was truncated by another process: safe state, stopping"));
    assert_non_null(strstr(out.c_str(), "hand: max finger force"));
}

TELEOPD_SUITE_MAIN(
    cmocka_unit_test(a_frozen_box_trips_the_supervisor),
    cmocka_unit_test(a_second_instance_never_harms_the_running_one),
    cmocka_unit_test(a_truncated_segment_stops_the_slave_safely))
