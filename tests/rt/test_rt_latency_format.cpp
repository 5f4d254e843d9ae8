// teleop-latency's output is cyclictest's: both programs are run with the same options and both
// outputs go through the one parser (rt/cyclictest_format.hpp), which checks every line's layout
// byte for byte; then the numbers in each must add up (bins to Total, Total + Overflows to loops).
// Finds cyclictest on PATH (rt-tests, installed by `make deps`) and teleop-latency in
// $TELEOP_LATENCY, else at <build>/bin/teleop-latency next to this suite's build tree.
#include <algorithm>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "rt/cyclictest_format.hpp"

#include "tests/support/cmocka.hpp"  // last: cmocka.h defines macros such as fail()

using namespace teleop::rt;

namespace {

std::string g_cyclictest;
std::string g_ours;

std::string find_on_path(const char* name) {
    const char* path = std::getenv("PATH");
    std::string dirs = path ? path : "/usr/bin:/bin";
    std::size_t i = 0;
    while (i <= dirs.size()) {
        const std::size_t colon = dirs.find(':', i);
        const std::string dir = dirs.substr(i, colon == std::string::npos ? std::string::npos : colon - i);
        const std::string candidate = (dir.empty() ? "." : dir) + "/" + name;
        if (access(candidate.c_str(), X_OK) == 0) return candidate;
        if (colon == std::string::npos) break;
        i = colon + 1;
    }
    return "";
}

std::string find_ours() {
    if (const char* env = std::getenv("TELEOP_LATENCY")) return env;
    char exe[PATH_MAX] = {};
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0) return "";
    const std::string self(exe, static_cast<std::size_t>(n));
    const std::size_t build = self.rfind("/build/");  // .../build[/asan|/tsan]/tests/<suite>
    if (build == std::string::npos) return "";
    return self.substr(0, build) + "/build/bin/teleop-latency";
}

struct Run {
    std::string output;
    int status = -1;
};

Run run(const std::string& program, const std::string& args) {
    Run r;
    const std::string cmd = program + " " + args;
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) return r;
    char buf[4096];
    std::size_t got;
    while ((got = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, got);
    r.status = pclose(p);
    return r;
}

LatencyOutput parse_or_fail(const std::string& who, const std::string& args, const std::string& program) {
    const Run r = run(program, args);
    if (r.status != 0) fail_msg("%s %s exited with status %d", who.c_str(), args.c_str(), r.status);
    LatencyOutput out;
    const std::string err = parse_latency_output(r.output, out);
    if (!err.empty()) fail_msg("%s %s: output does not parse: %s", who.c_str(), args.c_str(), err.c_str());
    return out;
}

unsigned long long ull(std::uint64_t v) { return static_cast<unsigned long long>(v); }

void check_histogram(const std::string& who, const LatencyOutput& out, std::size_t threads, std::size_t bins,
                     std::uint64_t loops) {
    if (!out.has_histogram || out.has_summary) fail_msg("%s: -q -h must print the histogram block only", who.c_str());
    assert_int_equal(out.threads.size(), threads);
    // The first thread to finish its loops ends the run (cyclictest's rule, and ours): that one
    // has exactly `loops` samples, the others at most as many.
    std::uint64_t most = 0;
    for (const ThreadLatency& t : out.threads) most = std::max(most, t.total + t.overflows);
    if (most != loops) fail_msg("%s: the longest thread has %llu samples, not %llu loops", who.c_str(), ull(most), ull(loops));
    for (const ThreadLatency& t : out.threads) {
        assert_int_equal(t.bins.size(), bins);
        std::uint64_t sum = 0;
        for (std::uint64_t c : t.bins) sum += c;
        if (sum != t.total) fail_msg("%s: bins add up to %llu, Total says %llu", who.c_str(), ull(sum), ull(t.total));
        if (t.total + t.overflows > loops) {
            fail_msg("%s: Total %llu + Overflows %llu > %llu loops", who.c_str(), ull(t.total), ull(t.overflows), ull(loops));
        }
        assert_true(t.overflow_cycles.size() <= bins);
        assert_int_equal(t.overflow_cycles.size() + t.overflow_others, t.overflows);
        for (std::size_t k = 0; k < t.overflow_cycles.size(); ++k) {
            assert_true(t.overflow_cycles[k] < loops);
            if (k) assert_true(t.overflow_cycles[k] > t.overflow_cycles[k - 1]);
        }
        assert_true(t.min_us <= t.avg_us && t.avg_us <= t.max_us);
        // min and max are whole µs, the same unit as the bins: they must be the outermost bins used
        const auto lo = static_cast<std::size_t>(t.min_us), hi = static_cast<std::size_t>(t.max_us);
        if (lo < bins) {
            assert_true(t.bins[lo] > 0);
            for (std::size_t b = 0; b < lo; ++b) assert_int_equal(t.bins[b], 0);
        }
        if (hi < bins) {
            assert_true(t.bins[hi] > 0);
            for (std::size_t b = hi + 1; b < bins; ++b) assert_int_equal(t.bins[b], 0);
            assert_int_equal(t.overflows, 0);
        } else {
            assert_true(t.overflows > 0);
        }
    }
}

}  // namespace

static int locate(void**) {
    g_cyclictest = find_on_path("cyclictest");
    if (g_cyclictest.empty()) {
        std::fprintf(stderr, "test_rt_latency_format: cyclictest is not on PATH; install rt-tests (`make deps`)\n");
        return -1;
    }
    g_ours = find_ours();
    if (g_ours.empty() || access(g_ours.c_str(), X_OK) != 0) {
        std::fprintf(stderr, "test_rt_latency_format: no teleop-latency at '%s'; build it (make build/bin/teleop-latency) "
                     "or set TELEOP_LATENCY\n", g_ours.c_str());
        return -1;
    }
    return 0;
}

static void histogram_200_us_2000_loops(void**) {
    const std::string args = "-q -h 200 -l 2000";
    check_histogram("cyclictest", parse_or_fail("cyclictest", args, g_cyclictest), 1, 200, 2000);
    check_histogram("teleop-latency", parse_or_fail("teleop-latency", args, g_ours), 1, 200, 2000);
}

static void two_thread_histogram_uses_tab_columns(void**) {
    const std::string args = "-q -h 50 -l 300 -t 2 -p 80 -m";
    check_histogram("cyclictest", parse_or_fail("cyclictest", args, g_cyclictest), 2, 50, 300);
    check_histogram("teleop-latency", parse_or_fail("teleop-latency", args, g_ours), 2, 50, 300);
}

static void summary_lines_match(void**) {
    const std::string args = "-q -l 200 -t 2 -p 80";
    for (const auto& [who, program] : {std::pair{"cyclictest", g_cyclictest}, std::pair{"teleop-latency", g_ours}}) {
        const LatencyOutput out = parse_or_fail(who, args, program);
        if (!out.has_summary || out.has_histogram) fail_msg("%s: -q without -h must print summary lines only", who);
        assert_int_equal(out.threads.size(), 2);
        // The first thread to finish ends the run; usually thread 0 (shorter interval), but a
        // stalled thread 0 (this VM shows 100 ms stalls for cyclictest too) lets thread 1 finish.
        if (std::max(out.threads[0].cycles, out.threads[1].cycles) != 200) fail_msg("%s: no thread ran 200 loops", who);
        for (std::size_t k = 0; k < 2; ++k) {
            const ThreadLatency& t = out.threads[k];
            assert_true(t.tid > 0);
            assert_int_equal(t.priority, 80);
            assert_int_equal(t.interval_us, 1000 + 500 * static_cast<long>(k));  // -d 500 default
            assert_true(t.cycles > 0 && t.cycles <= 200);
            assert_true(t.min_us <= t.avg_us && t.avg_us <= t.max_us);
            assert_true(t.min_us <= t.act_us && t.act_us <= t.max_us);
        }
    }
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(histogram_200_us_2000_loops),
        cmocka_unit_test(two_thread_histogram_uses_tab_columns),
        cmocka_unit_test(summary_lines_match),
    };
    return cmocka_run_group_tests(tests, locate, nullptr);
}
