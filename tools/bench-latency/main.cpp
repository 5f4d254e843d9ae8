// bench-latency: wake-up latency of teleop's PeriodicRunner against cyclictest on the same machine,
// same priority, interval and loop count, alternated A-B-B-A over several rounds so slow drifts in
// machine load fall on both. Both results go through the same cyclictest-format parser and the
// same quantile rule (rt::quantile_bin), so the reduction cannot favour either side.
// Prints `key: value` lines: medians over rounds and latency_p99_ratio_vs_cyclictest (ours/theirs).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "rt/cyclictest_format.hpp"
#include "rt/periodic_runner.hpp"
#include "rt/process.hpp"
#include "rt/version.hpp"

using namespace teleop;

namespace {

struct Options {
    int rounds = 3;
    long loops = 5000;
    long interval_us = 1000;
    int priority = 80;
    long bins = 10000;
};

struct Figures {
    double p50 = 0, p99 = 0, max = 0;
};

class IdleStep final : public rt::Step {
public:
    void step(rt::Nanos) noexcept override {}
};

Figures reduce(const rt::ThreadLatency& t) {
    auto at = [&](double q) {
        const std::size_t b = rt::quantile_bin(t.bins, t.overflows, q);
        return b >= t.bins.size() ? static_cast<double>(t.max_us) : static_cast<double>(b);
    };
    return Figures{at(0.50), at(0.99), static_cast<double>(t.max_us)};
}

bool parse_one(const std::string& text, const char* who, Figures& f) {
    rt::LatencyOutput out;
    const std::string err = rt::parse_latency_output(text, out);
    if (!err.empty() || out.threads.size() != 1) {
        std::fprintf(stderr, "bench-latency: %s output does not parse: %s\n", who, err.c_str());
        return false;
    }
    f = reduce(out.threads[0]);
    return true;
}

bool run_cyclictest(const Options& o, Figures& f) {
    const std::string cmd = "cyclictest -q -m -p " + std::to_string(o.priority) + " -i " + std::to_string(o.interval_us) +
                            " -l " + std::to_string(o.loops) + " -h " + std::to_string(o.bins);
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) return false;
    std::string text;
    char buf[8192];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) text.append(buf, n);
    if (pclose(p) != 0) {
        std::fprintf(stderr, "bench-latency: '%s' failed (is rt-tests installed? `make deps`)\n", cmd.c_str());
        return false;
    }
    return parse_one(text, "cyclictest", f);
}

bool run_ours(const Options& o, const rt::RtPlan& plan, Figures& f) {
    IdleStep idle;
    rt::PeriodicRunner runner(plan);
    rt::LoopConfig c;
    c.name = "bench-latency";
    c.period = o.interval_us * rt::kMicrosecond;
    c.priority = plan.fifo ? o.priority : 0;
    c.max_ticks = static_cast<std::uint64_t>(o.loops);
    c.latency_bins = static_cast<std::size_t>(o.bins);
    runner.add(idle, c);
    if (const std::string e = runner.start(); !e.empty()) {
        std::fprintf(stderr, "bench-latency: %s\n", e.c_str());
        return false;
    }
    runner.join();
    const rt::ThreadLatency t = rt::thread_latency(runner.latency(0), runner.counters(0).last_latency.load(),
                                                   runner.tid(0), runner.priority(0), c.period);
    return parse_one(rt::format_histogram({t}), "runner", f);
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

bool parse_args(int argc, char** argv, Options& o) {
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const bool has_next = i + 1 < argc;
        if (a == "--rounds" && has_next) o.rounds = std::atoi(argv[++i]);
        else if (a == "-l" && has_next) o.loops = std::atol(argv[++i]);
        else if (a == "-i" && has_next) o.interval_us = std::atol(argv[++i]);
        else if (a == "-p" && has_next) o.priority = std::atoi(argv[++i]);
        else if (a == "-h" && has_next) o.bins = std::atol(argv[++i]);
        else return false;
    }
    return o.rounds > 0 && o.loops > 0 && o.interval_us > 0 && o.priority >= 1 && o.priority <= 99 && o.bins > 0 &&
           o.bins <= 1'000'000;
}

}  // namespace

int main(int argc, char** argv) {
    if (teleop::answered_help_or_version(argc, argv, "bench-latency",
                                         "usage: bench-latency [--rounds N] [-l LOOPS] [-i INTERVAL_US] [-p PRIO] [-h BINS]\n"
                                         "defaults: 3 rounds, 5000 loops, 1000 us, priority 80, 10000 bins (docs/realtime.md)\n"))
        return 0;
    Options o;
    if (!parse_args(argc, argv, o)) {
        std::fprintf(stderr, "usage: bench-latency [--rounds N] [-l LOOPS] [-i INTERVAL_US] [-p PRIO] [-h BINS]\n"
                             "defaults: 3 rounds, 5000 loops, 1000 us, priority 80, 10000 bins\n");
        return 2;
    }
    rt::RtRequest req;
    req.priority = o.priority;
    const rt::RtPlan plan = rt::plan_realtime(rt::probe_environment(), req, rt::RtPolicy::kBestEffort);
    rt::RtProcess process(plan, nullptr);  // as cyclictest -m: memory locked, cpu_dma_latency held
    std::printf("bench: latency\n");
    std::printf("config: %d rounds x %ld loops, interval %ld us, SCHED_%s %d, mlockall %s, cpu_dma_latency %s\n",
                o.rounds, o.loops, o.interval_us, plan.fifo ? "FIFO" : "OTHER", plan.fifo ? o.priority : 0,
                process.memory_locked() ? "yes" : "no", process.cpu_dma_latency_held() ? "0" : "not held");
    std::vector<double> c50, c99, cmax, r50, r99, rmax;
    for (int r = 0; r < o.rounds; ++r) {
        Figures ct, ours;
        const bool cyclictest_first = r % 2 == 0;  // A-B, B-A, A-B ...
        if (cyclictest_first && !run_cyclictest(o, ct)) return 1;
        if (!run_ours(o, plan, ours)) return 1;
        if (!cyclictest_first && !run_cyclictest(o, ct)) return 1;
        std::printf("round_%d: cyclictest p50 %.0f p99 %.0f max %.0f us; runner p50 %.0f p99 %.0f max %.0f us\n", r + 1,
                    ct.p50, ct.p99, ct.max, ours.p50, ours.p99, ours.max);
        std::fflush(stdout);
        c50.push_back(ct.p50); c99.push_back(ct.p99); cmax.push_back(ct.max);
        r50.push_back(ours.p50); r99.push_back(ours.p99); rmax.push_back(ours.max);
    }
    const double p99_ct = median(c99), p99_ours = median(r99);
    std::printf("cyclictest_p50_us: %.1f\ncyclictest_p99_us: %.1f\ncyclictest_max_us: %.1f\n", median(c50), p99_ct, median(cmax));
    std::printf("runner_p50_us: %.1f\nrunner_p99_us: %.1f\nrunner_max_us: %.1f\n", median(r50), p99_ours, median(rmax));
    std::printf("latency_p99_ratio_vs_cyclictest: %.3f\n", p99_ct > 0 ? p99_ours / p99_ct : 0.0);
    return 0;
}
