// The link's counters are written by the link thread and read by others (telemetry, the drop
// reporter) while it runs: relaxed atomics, no locks. Under TSan this suite checks there is no
// data race; in every build that a reader sees each counter grow monotonically and that the
// reporter's lines add up to the final totals.
#include <atomic>
#include <string>
#include <thread>

#include "ipc/link/drop_log.hpp"
#include "tests/ipc/link/harness.hpp"
// cmocka.h defines fail() as a macro: include it after the standard headers.
#include "tests/support/cmocka.hpp"

using namespace teleop::link;
using namespace teleop::link::test;

static void reporter_reads_while_link_runs(void**) {
    Rig r(8);
    LinkFaults f;
    f.duplicate = 0.3;
    f.corrupt = 0.1;
    f.reorder = 0.1;
    r.link.set_faults_a_to_b(f);
    r.link.set_faults_b_to_a(f);
    r.master_tap.recording = false;
    r.slave_tap.recording = false;
    std::atomic<bool> done{false};
    std::uint64_t reported = 0, polls = 0;
    bool monotonic = true;
    std::thread reader([&] {
        DropReporter rep(0);  // no rate limit here: every change becomes a line
        std::uint64_t last_fresh = 0, last_drops = 0;
        teleop::rt::Nanos t = 0;
        const auto take = [&] {
            for (const std::string& line : rep.poll(r.slave.counters(), t += 1000)) {
                if (line.find("dropped ") == std::string::npos) continue;  // a life event line
                const auto at = line.find("dropped ") + 8;
                reported += std::stoull(line.substr(at));
            }
        };
        while (!done.load(std::memory_order_acquire)) {
            const std::uint64_t fresh = r.slave.counters().fresh.load(std::memory_order_relaxed);
            const std::uint64_t drops = r.slave.counters().total_drops();
            monotonic = monotonic && fresh >= last_fresh && drops >= last_drops;
            last_fresh = fresh;
            last_drops = drops;
            take();
            ++polls;
            std::this_thread::yield();
        }
        take();
    });
    r.run(4000);
    done.store(true, std::memory_order_release);
    reader.join();
    assert_true(monotonic);
    assert_true(polls > 0);
    assert_true(r.slave.counters().total_drops() > 100);
    assert_int_equal(reported, r.slave.counters().total_drops());
}

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(reporter_reads_while_link_runs)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
