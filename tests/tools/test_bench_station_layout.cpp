// bench-station's CPU layouts (tools/bench-station/layout.hpp) and what it reads of them from
// /proc (procfs.hpp): deployed takes the highest CPU this process may use for the pinned loops and
// puts the process (so everything it starts afterwards) on the others; shared changes nothing;
// with one CPU the default is shared and deployed is refused by name. Each case restores the
// affinity the suite started with.
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <string>
#include <thread>
#include <vector>

#include "tools/bench-station/layout.hpp"
#include "tools/bench-station/procfs.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using bench_station::Layout;

namespace {

cpu_set_t g_start;

int setup(void**) { return sched_getaffinity(0, sizeof g_start, &g_start); }
void restore() { sched_setaffinity(0, sizeof g_start, &g_start); }

std::string self_task() { return "/proc/self/task/" + std::to_string(gettid()); }

// The kernel's list for a set of CPUs, for the cases with two or more: "0", "0-2", "0,3".
std::string list_of(const std::vector<int>& cpus) {
    std::string s;
    for (std::size_t i = 0; i < cpus.size();) {
        std::size_t j = i;
        while (j + 1 < cpus.size() && cpus[j + 1] == cpus[j] + 1) ++j;
        s += (s.empty() ? "" : ",") + std::to_string(cpus[i]) + (j > i ? "-" + std::to_string(cpus[j]) : "");
        i = j + 1;
    }
    return s;
}

}  // namespace

static void deployed_splits_the_cpus_and_the_process_takes_the_housekeeping_ones(void**) {
    const std::vector<int> cpus = Layout::allowed_cpus();
    if (cpus.size() < 2) skip();  // the one-CPU case below covers such a machine
    std::string why;
    const Layout l = Layout::choose("", &why);
    assert_true(why.empty());
    assert_true(l.deployed);
    assert_int_equal(l.rt_cpu, cpus.back());
    assert_int_equal(l.loop_cpu(), cpus.back());
    assert_int_equal(l.housekeeping.size(), cpus.size() - 1);
    assert_string_equal(l.apply().c_str(), "");
    const std::string want = list_of(l.housekeeping);
    assert_string_equal(bench_station::cpus_allowed(self_task()).c_str(), want.c_str());
    // a thread (or a child) started afterwards inherits it: the WebSocket reader, teleopd, Chromium
    std::string seen;
    std::thread([&] { seen = bench_station::cpus_allowed(self_task()); }).join();
    assert_string_equal(seen.c_str(), want.c_str());
    const std::string census = bench_station::affinity_census({getpid()});
    assert_true(census.rfind(want + ": ", 0) == 0);
    assert_true(census.find(" in 1 processes") != std::string::npos);
    restore();
}

static void shared_changes_nothing(void**) {
    std::string why;
    const Layout l = Layout::choose("shared", &why);
    assert_true(why.empty());
    assert_false(l.deployed);
    assert_int_equal(l.loop_cpu(), -1);
    const std::string before = bench_station::cpus_allowed(self_task());
    assert_string_equal(l.apply().c_str(), "");
    assert_string_equal(bench_station::cpus_allowed(self_task()).c_str(), before.c_str());
}

static void one_cpu_defaults_to_shared_and_refuses_deployed(void**) {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(static_cast<std::size_t>(Layout::allowed_cpus().front()), &one);
    assert_int_equal(sched_setaffinity(0, sizeof one, &one), 0);
    std::string why;
    assert_false(Layout::choose("", &why).deployed);
    assert_true(why.empty());
    assert_false(Layout::choose("deployed", &why).deployed);
    assert_true(why.find("needs two CPUs") != std::string::npos);
    restore();
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(deployed_splits_the_cpus_and_the_process_takes_the_housekeeping_ones),
        cmocka_unit_test(shared_changes_nothing),
        cmocka_unit_test(one_cpu_defaults_to_shared_and_refuses_deployed),
    };
    return cmocka_run_group_tests(tests, setup, nullptr);
}
