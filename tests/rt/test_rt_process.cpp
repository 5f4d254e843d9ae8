// The real-time policy decision, from injected environments (so both policies are covered on any
// kernel), and the real probe and set-up on this machine.
#include <string>

#include "rt/periodic_runner.hpp"
#include "rt/process.hpp"

#include "tests/support/cmocka.hpp"  // last: cmocka.h defines macros such as fail()

using namespace teleop::rt;

static RtEnvironment full_rt() {
    RtEnvironment env;
    env.preempt_rt = true;
    env.realtime_file = "1";
    env.kernel = "6.1.0-rt-amd64";
    env.rtprio_limit = 99;
    env.memlock_limit = kUnlimited;
    env.cpu_dma_latency_writable = true;
    return env;
}

static bool contains(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }

static void full_rt_machine_runs_fifo_without_warning(void**) {
    for (RtPolicy policy : {RtPolicy::kEnforce, RtPolicy::kBestEffort}) {
        const RtPlan plan = plan_realtime(full_rt(), RtRequest{}, policy);
        assert_false(plan.refused);
        assert_true(plan.fifo);
        assert_int_equal(plan.priority, 80);
        assert_true(plan.lock_memory);
        assert_true(plan.hold_cpu_dma_latency);
        assert_string_equal(plan.message.c_str(), "");
    }
}

static void enforce_refuses_a_stock_kernel_naming_the_fix(void**) {
    RtEnvironment env = full_rt();
    env.preempt_rt = false;
    env.realtime_file = "missing";
    const RtPlan plan = plan_realtime(env, RtRequest{}, RtPolicy::kEnforce);
    assert_true(plan.refused);
    assert_true(contains(plan.message, "1 requirement is missing"));
    assert_true(contains(plan.message, "not PREEMPT_RT (/sys/kernel/realtime: missing)"));
    assert_true(contains(plan.message, "linux-image-rt-amd64"));
    assert_false(contains(plan.message, "RLIMIT_RTPRIO"));
}

static void enforce_lists_every_missing_piece(void**) {
    RtEnvironment env;  // nothing at all
    env.kernel = "6.1.0-amd64";
    env.realtime_file = "0";
    env.memlock_limit = 8u << 20;
    env.cpu_dma_latency_error = "Permission denied";
    const RtPlan plan = plan_realtime(env, RtRequest{}, RtPolicy::kEnforce);
    assert_true(plan.refused);
    assert_true(contains(plan.message, "4 requirements are missing"));
    assert_true(contains(plan.message, "/sys/kernel/realtime: 0"));
    assert_true(contains(plan.message, "RLIMIT_RTPRIO is 0"));
    assert_true(contains(plan.message, "rtprio 99"));
    assert_true(contains(plan.message, "RLIMIT_MEMLOCK is 8388608 bytes"));
    assert_true(contains(plan.message, "memlock unlimited"));
    assert_true(contains(plan.message, "/dev/cpu_dma_latency for writing (Permission denied)"));
    // a refused plan does not start a process or a runner
    RtProcess process(plan, nullptr);
    assert_false(process.ok());
    assert_string_equal(process.error().c_str(), plan.message.c_str());
    PeriodicRunner runner(plan);
    assert_string_equal(runner.start().c_str(), plan.message.c_str());
}

static void best_effort_falls_back_to_sched_other(void**) {
    RtEnvironment env = full_rt();
    env.preempt_rt = false;
    env.rtprio_limit = 0;
    env.memlock_limit = 64u << 10;
    const RtPlan plan = plan_realtime(env, RtRequest{}, RtPolicy::kBestEffort);
    assert_false(plan.refused);
    assert_false(plan.fifo);
    assert_int_equal(plan.priority, 0);
    assert_false(plan.lock_memory);
    assert_true(plan.hold_cpu_dma_latency);
    assert_true(contains(plan.message, "best effort"));
    assert_true(contains(plan.message, "running SCHED_OTHER, memory not locked"));
    // the warning is given once, by RtProcess, and kept for callers
    RtProcess process(plan, nullptr);
    assert_true(process.ok());
    assert_string_equal(process.warning().c_str(), plan.message.c_str());
}

static void capabilities_stand_in_for_rlimits(void**) {
    RtEnvironment env = full_rt();
    env.rtprio_limit = 0;
    env.memlock_limit = 64u << 10;
    env.cap_sys_nice = true;
    env.cap_ipc_lock = true;
    const RtPlan plan = plan_realtime(env, RtRequest{}, RtPolicy::kEnforce);
    assert_false(plan.refused);
    assert_true(plan.fifo);
    assert_true(plan.lock_memory);
}

static void rtprio_limit_must_cover_the_priority(void**) {
    RtEnvironment env = full_rt();
    env.rtprio_limit = 50;
    RtRequest req;
    req.priority = 50;
    assert_false(plan_realtime(env, req, RtPolicy::kEnforce).refused);
    req.priority = 51;
    const RtPlan plan = plan_realtime(env, req, RtPolicy::kEnforce);
    assert_true(plan.refused);
    assert_true(contains(plan.message, "priority 51 is not permitted (RLIMIT_RTPRIO is 50"));
}

static void priority_zero_and_out_of_range(void**) {
    RtRequest req;
    req.priority = 0;  // SCHED_OTHER on purpose: fine for best effort, never for enforce
    RtPlan plan = plan_realtime(full_rt(), req, RtPolicy::kBestEffort);
    assert_false(plan.fifo);
    assert_string_equal(plan.message.c_str(), "");
    assert_true(plan_realtime(full_rt(), req, RtPolicy::kEnforce).refused);
    req.priority = 120;
    plan = plan_realtime(full_rt(), req, RtPolicy::kEnforce);
    assert_true(plan.refused);
    assert_true(contains(plan.message, "outside 1..99"));
}

static void memory_lock_not_requested_is_not_missing(void**) {
    RtEnvironment env = full_rt();
    env.memlock_limit = 0;
    RtRequest req;
    req.lock_memory = false;
    req.hold_cpu_dma_latency = false;
    env.cpu_dma_latency_writable = false;
    const RtPlan plan = plan_realtime(env, req, RtPolicy::kEnforce);
    assert_false(plan.refused);
    assert_false(plan.lock_memory);
    assert_false(plan.hold_cpu_dma_latency);
}

static void real_probe_and_setup_on_this_machine(void**) {
    const RtEnvironment env = probe_environment();
    assert_true(env.realtime_file == "missing" || env.realtime_file == "0" || env.realtime_file == "1");
    assert_int_equal(env.preempt_rt, env.realtime_file == "1");
    assert_false(env.kernel.empty());
    const RtPlan enforce = plan_realtime(env, RtRequest{}, RtPolicy::kEnforce);
    assert_int_equal(enforce.refused, !env.preempt_rt || !enforce.fifo || !enforce.lock_memory ||
                                          !enforce.hold_cpu_dma_latency);
    const RtPlan best = plan_realtime(env, RtRequest{}, RtPolicy::kBestEffort);
    assert_false(best.refused);
    RtProcess process(best, nullptr);
    assert_true(process.ok());
    assert_int_equal(process.memory_locked(), best.lock_memory);
    assert_int_equal(process.cpu_dma_latency_held(), best.hold_cpu_dma_latency);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(full_rt_machine_runs_fifo_without_warning),
        cmocka_unit_test(enforce_refuses_a_stock_kernel_naming_the_fix),
        cmocka_unit_test(enforce_lists_every_missing_piece),
        cmocka_unit_test(best_effort_falls_back_to_sched_other),
        cmocka_unit_test(capabilities_stand_in_for_rlimits),
        cmocka_unit_test(rtprio_limit_must_cover_the_priority),
        cmocka_unit_test(priority_zero_and_out_of_range),
        cmocka_unit_test(memory_lock_not_requested_is_not_missing),
        cmocka_unit_test(real_probe_and_setup_on_this_machine),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
