// bench-station's CPU layouts (tools/bench-station/layout.hpp) and what it reads of them from
// /proc (procfs.hpp): deployed takes the highest CPU this process may use for the pinned loops (the
// highest isolated one where the kernel isolates CPUs) and puts the process (so everything it
// starts afterwards) on the others; shared changes nothing; with one CPU the default is shared and
// deployed is refused by name. Each case restores the affinity the suite started with.
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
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
    const Layout l = Layout::choose("", &why, {});  // as if nothing were isolated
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

// The rig: isolcpus leaves the loops' CPUs out of the default affinity, and the loops go there.
static void an_isolated_cpu_takes_the_loops(void**) {
    const std::vector<int> cpus = Layout::allowed_cpus();
    if (cpus.size() < 2) skip();
    std::string why;
    const Layout l = Layout::choose("deployed", &why, {cpus.front()});
    assert_true(why.empty());
    assert_int_equal(l.rt_cpu, cpus.front());
    assert_true(std::find(l.housekeeping.begin(), l.housekeeping.end(), cpus.front()) == l.housekeeping.end());
    assert_int_equal(l.housekeeping.size(), cpus.size() - 1);
}

// The kernel's list format, with ranges and CPUs that do not exist left out.
static void isolated_lists_are_read_as_the_kernel_writes_them(void**) {
    const std::string path = "/tmp/bench-station-isolated-" + std::to_string(getpid());
    const auto read = [&](const char* text) {
        FILE* f = std::fopen(path.c_str(), "w");
        std::fputs(text, f);
        std::fclose(f);
        return Layout::isolated_cpus(path);
    };
    assert_true(read("\n").empty());
    assert_true(read("0\n") == std::vector<int>{0});
    const long n = sysconf(_SC_NPROCESSORS_CONF);
    if (n >= 2) assert_true(read("0-1\n") == (std::vector<int>{0, 1}));
    if (n >= 2) assert_true(read("0,1\n") == (std::vector<int>{0, 1}));
    assert_true(read("100000\n").empty());
    std::remove(path.c_str());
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
    assert_false(Layout::choose("", &why, {}).deployed);
    assert_true(why.empty());
    assert_false(Layout::choose("deployed", &why, {}).deployed);
    assert_true(why.find("needs two CPUs") != std::string::npos);
    restore();
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(deployed_splits_the_cpus_and_the_process_takes_the_housekeeping_ones),
        cmocka_unit_test(an_isolated_cpu_takes_the_loops),
        cmocka_unit_test(isolated_lists_are_read_as_the_kernel_writes_them),
        cmocka_unit_test(shared_changes_nothing),
        cmocka_unit_test(one_cpu_defaults_to_shared_and_refuses_deployed),
    };
    return cmocka_run_group_tests(tests, setup, nullptr);
}
