// teleop-latency: cyclictest's measurement (wake-up latency of a thread sleeping to absolute
// deadlines) made with teleop's own PeriodicRunner, so it shows what teleopd's loops will see.
// Output is cyclictest's: summary lines, -h histogram, --json.
#include <csignal>
#include <cstdio>
#include <thread>
#include <unistd.h>

#include "rt/clocks.hpp"
#include "rt/periodic_runner.hpp"
#include "rt/process.hpp"
#include "rt/version.hpp"
#include "tools/teleop-latency/options.hpp"
#include "tools/teleop-latency/report.hpp"

using namespace teleop;

namespace {

volatile std::sig_atomic_t g_signal = 0;
void on_signal(int) { g_signal = 1; }

// The measured loop body does nothing: as in cyclictest, what is measured is the wake-up path.
class IdleStep final : public rt::Step {
public:
    void step(rt::Nanos) noexcept override {}
};

rt::ThreadLatency live(const rt::PeriodicRunner& runner, std::size_t i) {
    const rt::LoopCounters& c = runner.counters(i);
    constexpr auto r = std::memory_order_relaxed;
    rt::ThreadLatency t;
    t.tid = runner.tid(i);
    t.priority = runner.priority(i);
    t.interval_us = static_cast<long>(runner.config(i).period / rt::kMicrosecond);
    t.cycles = c.ticks.load(std::memory_order_acquire);
    auto us = [](rt::Nanos v) { return static_cast<long>((v < 0 ? 0 : v) / rt::kMicrosecond); };
    t.min_us = t.cycles ? us(c.min_latency.load(r)) : 1000000;  // cyclictest shows 1000000 before a sample
    t.act_us = us(c.last_latency.load(r));
    t.max_us = us(c.max_latency.load(r));
    t.avg_us = t.cycles ? us(c.latency_sum.load(r) / static_cast<rt::Nanos>(t.cycles)) : 0;
    return t;
}

void print_status(const rt::PeriodicRunner& runner, bool fifo, bool first) {
    if (!first) std::printf("\033[%zuA", runner.size() + 2);
    std::printf("%s\n\n", tools::policy_header(fifo).c_str());
    for (std::size_t i = 0; i < runner.size(); ++i) {
        std::printf("%s\n", rt::format_summary_line(static_cast<int>(i), live(runner, i)).c_str());
    }
    std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
    if (answered_version(argc, argv, "teleop-latency")) return 0;
    tools::LatencyOptions o;
    if (const std::string e = tools::parse_latency_options(argc, argv, o); !e.empty()) {
        std::fprintf(stderr, "teleop-latency: %s\n%s", e.c_str(), tools::latency_usage());
        return 2;
    }
    if (o.help) {
        std::fputs(tools::latency_usage(), stdout);
        return 0;
    }
    rt::RtRequest request;
    request.priority = o.priority;
    request.lock_memory = o.mlockall;
    const rt::RtEnvironment env = rt::probe_environment();
    const rt::RtPlan plan =
        rt::plan_realtime(env, request, o.enforce ? rt::RtPolicy::kEnforce : rt::RtPolicy::kBestEffort);
    if (plan.refused) {
        std::fprintf(stderr, "teleop-latency: %s\n", plan.message.c_str());
        return 1;
    }
    rt::RtProcess process(plan, stderr);
    if (!process.ok()) {
        std::fprintf(stderr, "teleop-latency: %s\n", process.error().c_str());
        return 1;
    }
    if (process.cpu_dma_latency_held()) std::printf("# /dev/cpu_dma_latency set to 0us\n");

    IdleStep idle;
    rt::PeriodicRunner runner(plan);
    const long cpus = sysconf(_SC_NPROCESSORS_ONLN);
    std::vector<int> cpu_of(static_cast<std::size_t>(o.threads), -1);
    for (int k = 0; k < o.threads; ++k) {
        rt::LoopConfig c;
        c.name = "latency/" + std::to_string(k);
        c.period = (o.interval_us + k * o.distance_us) * rt::kMicrosecond;
        c.priority = plan.fifo ? o.priority : 0;
        if (o.affinity) c.cpu = o.cpus.empty() ? static_cast<int>(k % cpus) : o.cpus[static_cast<std::size_t>(k) % o.cpus.size()];
        c.max_ticks = o.loops;
        c.ends_run = true;  // as cyclictest: the first thread to finish ends the run
        if (o.duration_s > 0) {
            auto by_time = static_cast<std::uint64_t>(o.duration_s * 1e9 / static_cast<double>(c.period));
            if (by_time == 0) by_time = 1;
            if (c.max_ticks == 0 || by_time < c.max_ticks) c.max_ticks = by_time;
        }
        c.latency_bins = o.histogram_us > 0 ? static_cast<std::size_t>(o.histogram_us) : 1000;
        cpu_of[static_cast<std::size_t>(k)] = c.cpu;
        runner.add(idle, c);
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    const std::string start_time = tools::time_stamp();
    if (const std::string e = runner.start(); !e.empty()) {
        std::fprintf(stderr, "teleop-latency: %s\n", e.c_str());
        return 1;
    }
    bool first = true;
    while (!runner.finished() && !g_signal) {
        if (!o.quiet) print_status(runner, plan.fifo, first);
        first = false;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    runner.stop();
    runner.join();
    if (!o.quiet) print_status(runner, plan.fifo, first);

    std::vector<rt::ThreadLatency> threads;
    std::vector<tools::ThreadResult> results;
    for (std::size_t i = 0; i < runner.size(); ++i) {
        const rt::Histogram& h = runner.latency(i);
        rt::ThreadLatency t = rt::thread_latency(h, runner.counters(i).last_latency.load(), runner.tid(i),
                                                 runner.priority(i), runner.config(i).period);
        if (o.quiet && o.histogram_us == 0) std::printf("%s\n", rt::format_summary_line(static_cast<int>(i), t).c_str());
        results.push_back({t, h.mean() / 1e3, cpu_of[i]});
        threads.push_back(std::move(t));
    }
    if (o.histogram_us > 0) std::fputs(rt::format_histogram(threads).c_str(), stdout);
    std::fflush(stdout);
    if (!o.json_file.empty()) {
        if (const std::string e = tools::write_json(o.json_file, o, results, start_time, tools::time_stamp(), env.preempt_rt);
            !e.empty()) {
            std::fprintf(stderr, "teleop-latency: %s\n", e.c_str());
            return 1;
        }
    }
    return 0;
}
