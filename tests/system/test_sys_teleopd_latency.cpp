// The "latency" channel (issue 12): teleopd counts every wake-up of every loop in its runner, not a
// sample of them. A lone slave runs; for each publication of the chores loop, each loop's bins
// (nine slices of 32, every one present) sum to at least the ticks the same tick's "loops" record
// read just before and at most the ticks of the next one: every tick counted, none twice. The
// slave's fifth loop (chores, not in the "loops" channel) is published too.
#include <sys/socket.h>
#include <netinet/in.h>
#include <arpa/inet.h>

#include <algorithm>
#include <map>

#include "tests/support/wait.hpp"
#include "tests/system/teleopd_run.hpp"
#include "tests/support/ports.hpp"

using namespace sys_test;

namespace {

struct Publication {
    std::uint64_t sum[8] = {};
    int slices[8] = {};
};

}  // namespace

static void every_wake_up_is_counted_once(void**) {
    Scratch s;
    const std::string seg = "lat-" + std::to_string(getpid());
    const std::vector<std::uint16_t> port = test::free_udp_ports(1);  // lone_slave's peer is port + 1: most likely free too
    assert_int_equal(port.size(), 1);
    const std::string cfg = lone_slave(s, "slave.toml", port[0], seg);
    tools::Child c = start_box(s, "slave", cfg);
    assert_true(wait_for_ticks(seg, 500, c));
    auto r = ipc::SegmentReader::open(seg);
    assert_true(static_cast<bool>(r));
    auto loops = r.value().cursor("loops", ipc::ChannelCursor::Start::oldest);
    auto lat = r.value().cursor("latency", ipc::ChannelCursor::Start::oldest);
    assert_true(static_cast<bool>(loops));
    assert_true(static_cast<bool>(lat));
    std::map<std::int64_t, app::LoopsSample> ticks;
    std::map<std::int64_t, Publication> pubs;
    constexpr int kSlices = static_cast<int>(rt::kLatencyBins / app::kLatencySlice);
    // three publications past 500 hand ticks, complete on both channels, each with its successor in "loops"
    auto complete = [&] {
        app::LoopsSample l{};
        while (loops.value().next(&l) == ipc::ChannelCursor::Poll::sample) ticks[l.t_ns] = l;
        app::LatencySample x{};
        while (lat.value().next(&x) == ipc::ChannelCursor::Poll::sample) {
            assert_true(x.loop < 8);
            assert_int_equal(x.first_bin % app::kLatencySlice, 0);
            Publication& p = pubs[x.t_ns];
            if (x.first_bin == 0) p.sum[x.loop] += x.late;  // every slice repeats the loop's late count: once
            for (std::uint64_t n : x.n) p.sum[x.loop] += n;
            ++p.slices[x.loop];
        }
        int n = 0;
        for (const auto& [t, p] : pubs)
            if (p.slices[4] == kSlices && p.sum[0] >= 500 && ticks.count(t) && ticks.upper_bound(t) != ticks.end()) ++n;
        return n >= 3;
    };
    assert_true(teleop::test::wait_until(complete, 20));
    assert_int_equal(lat.value().lost(), 0);
    int checked = 0;
    std::uint64_t most_hand = 0, most_chores = 0;
    for (const auto& [t, p] : pubs) {
        if (p.slices[4] != kSlices || !ticks.count(t) || ticks.upper_bound(t) == ticks.end()) continue;
        const app::LoopsSample& now = ticks.at(t);
        const app::LoopsSample& next = ticks.upper_bound(t)->second;
        for (int i = 0; i < 4; ++i) {
            assert_int_equal(p.slices[i], kSlices);
            if (p.sum[i] < now.ticks[i] || p.sum[i] > next.ticks[i])
                fail_msg("loop %d at %lld: %llu wake-ups counted, ticks %llu then %llu", i, static_cast<long long>(t),
                         static_cast<unsigned long long>(p.sum[i]), static_cast<unsigned long long>(now.ticks[i]),
                         static_cast<unsigned long long>(next.ticks[i]));
        }
        most_hand = std::max(most_hand, p.sum[0]);
        most_chores = std::max(most_chores, p.sum[4]);
        ++checked;
    }
    assert_true(checked >= 3);
    assert_true(most_hand >= 500);  // the 1 kHz hand loop, past wait_for_ticks
    assert_true(most_chores >= 1);  // the chores loop itself
    tools::signal(c, SIGINT);
    bool exited = false;
    output_at_exit(s, "slave", c, &exited);
    assert_true(exited);
}

TELEOPD_SUITE_MAIN(cmocka_unit_test(every_wake_up_is_counted_once))
