// "No heap allocation and no page fault inside a loop after start-up": 10,000 ticks of the
// periodic runner (real thread, SCHED_FIFO where permitted) and of the lockstep runner (with the
// supervisor) with a trivial step, counted by tests/support/alloc_counter (malloc/new interposed in
// the default build, sanitizer allocator hooks under ASan/TSan) and getrusage(RUSAGE_THREAD).
#include <sys/resource.h>

#include <cstdint>
#include <cstdlib>
#include <memory>

#include "rt/lockstep_runner.hpp"
#include "rt/periodic_runner.hpp"
#include "rt/rate_supervisor.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/alloc_interpose.hpp"  // this suite's one copy of the replacements

#include "tests/support/cmocka.hpp"  // last: cmocka.h defines macros such as fail()

using namespace teleop::rt;
using teleop::test::AllocCounts;

#ifdef __SANITIZE_THREAD__
// TSan appends every memory access of a thread to a history buffer that it faults in page by
// page as it fills (measured: ~140 faults per 10,000 ticks, all inside the runtime, none with
// history_size=0). Race detection itself stays on; only the depth of the "previous access" stack
// in reports shrinks, so the fault count below measures our code and not the sanitizer's.
extern "C" const char* __tsan_default_options() { return "history_size=0"; }
#endif

namespace {

constexpr std::uint64_t kWarmup = 1000;
constexpr std::uint64_t kMeasured = 10'000;

std::uint64_t thread_faults() {
    rusage ru{};
    getrusage(RUSAGE_THREAD, &ru);
    return static_cast<std::uint64_t>(ru.ru_minflt + ru.ru_majflt);
}

// Trivial step that snapshots the counters of its own thread at the end of the warm-up and
// after kMeasured more ticks (getrusage is a test probe here, not part of the step under test).
class ProbeStep final : public Step {
public:
    void step(Nanos) noexcept override {
        if (n == kWarmup) {
            allocs_before = teleop::test::alloc_counts();
            faults_before = thread_faults();
        } else if (n == kWarmup + kMeasured) {
            allocs_after = teleop::test::alloc_counts();
            faults_after = thread_faults();
        }
        ++n;
    }
    std::uint64_t n = 0;
    AllocCounts allocs_before, allocs_after;
    std::uint64_t faults_before = 0, faults_after = 0;
};

struct NoTrip final : TripHandler {
    void on_trip(const Trip&) noexcept override { ++trips; }
    int trips = 0;
};

void start_counter() {
    const char* why = "";
    if (!teleop::test::alloc_counter_start(&why)) fail_msg("allocation counter inactive: %s", why);
}

__attribute__((noinline)) void* escape(void* p) {
    asm volatile("" : : "g"(p) : "memory");
    return p;
}

}  // namespace

// The counter itself must see allocations, or a zero below would prove nothing.
static void counter_counts_malloc_and_new(void**) {
    start_counter();
    const AllocCounts before = teleop::test::alloc_counts();
    void* p = escape(std::malloc(64));
    std::free(escape(p));
    auto* q = static_cast<int*>(escape(new int(5)));
    delete q;
    auto v = std::make_unique<char[]>(100);
    escape(v.get());
    v.reset();
    const AllocCounts after = teleop::test::alloc_counts();
    print_message("alloc counter: %s\n", teleop::test::alloc_counter_mechanism());
    assert_true(after.allocations - before.allocations >= 3);
    assert_true(after.frees - before.frees >= 3);
}

static void periodic_runner_ticks_without_allocating_or_faulting(void**) {
    start_counter();
    const RtPlan plan = plan_realtime(probe_environment(), RtRequest{}, RtPolicy::kBestEffort);
    RtProcess process(plan, nullptr);  // mlockall where permitted, as teleopd does
    assert_true(process.ok());
    ProbeStep step;
    PeriodicRunner runner(plan);
    LoopConfig c;
    c.name = "noalloc";
    c.period = 100 * kMicrosecond;
    c.priority = 80;
    c.max_ticks = kWarmup + kMeasured + 1;
    runner.add(step, c);
    assert_string_equal(runner.start().c_str(), "");
    runner.join();
    assert_int_equal(step.n, kWarmup + kMeasured + 1);
    print_message("periodic: %llu allocations, %llu frees, %llu page faults in %llu ticks (%llu overruns)\n",
                  static_cast<unsigned long long>(step.allocs_after.allocations - step.allocs_before.allocations),
                  static_cast<unsigned long long>(step.allocs_after.frees - step.allocs_before.frees),
                  static_cast<unsigned long long>(step.faults_after - step.faults_before),
                  static_cast<unsigned long long>(kMeasured),
                  static_cast<unsigned long long>(runner.counters(0).overruns.load()));
    assert_int_equal(step.allocs_after.allocations - step.allocs_before.allocations, 0);
    assert_int_equal(step.allocs_after.frees - step.allocs_before.frees, 0);
    assert_int_equal(step.faults_after - step.faults_before, 0);
}

static void lockstep_runner_and_supervisor_tick_without_allocating_or_faulting(void**) {
    start_counter();
    const RtPlan plan = plan_realtime(probe_environment(), RtRequest{}, RtPolicy::kBestEffort);
    RtProcess process(plan, nullptr);
    ProbeStep step;
    NoTrip handler;
    RateSupervisor sup(SupervisorConfig{}, handler);
    LockstepRunner runner(5);
    const std::size_t i = runner.add(step, kMillisecond, 0, 90, "probe");
    sup.watch("probe", runner.counters(i), kMillisecond);
    runner.add(sup, 10 * kMillisecond, 0, 10, "supervisor");
    runner.run_for(static_cast<Nanos>(kWarmup + kMeasured + 1) * kMillisecond);
    assert_int_equal(step.n, kWarmup + kMeasured + 1);
    print_message("lockstep: %llu allocations, %llu page faults, memory locked %d\n",
                  static_cast<unsigned long long>(step.allocs_after.allocations - step.allocs_before.allocations),
                  static_cast<unsigned long long>(step.faults_after - step.faults_before), process.memory_locked());
    assert_int_equal(step.allocs_after.allocations - step.allocs_before.allocations, 0);
    assert_int_equal(step.allocs_after.frees - step.allocs_before.frees, 0);
    assert_int_equal(step.faults_after - step.faults_before, 0);
    assert_int_equal(handler.trips, 0);
    assert_int_equal(sup.health(0).rate_faults, 0);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(counter_counts_malloc_and_new),
        cmocka_unit_test(periodic_runner_ticks_without_allocating_or_faulting),
        cmocka_unit_test(lockstep_runner_and_supervisor_tick_without_allocating_or_faulting),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
