// The loops' live latency bins (rt/latency_bins.hpp): the layout (1 µs bins below 32 µs, then 32
// per octave to 8192 µs, contiguous, every value in the bin whose edges hold it), every tick of
// LoopCounters::on_tick counted in its bin, and the interpolated quantile that bench-station uses.
#include <cstdint>
#include <vector>

#include "rt/latency_bins.hpp"
#include "rt/loop_counters.hpp"

#include "tests/support/cmocka.hpp"  // last: cmocka.h defines macros such as fail()

using namespace teleop::rt;

static void the_layout_is_log_linear(void**) {
    assert_int_equal(kLatencyBins, 288);
    assert_int_equal(latency_bin(-5), 0);  // a clock oddity lands in bin 0
    assert_int_equal(latency_bin(999), 0);
    assert_int_equal(latency_bin(31 * kMicrosecond + 999), 31);
    assert_int_equal(latency_bin(32 * kMicrosecond), 32);
    assert_int_equal(latency_bin(63 * kMicrosecond + 999), 63);
    assert_int_equal(latency_bin(64 * kMicrosecond), 64);
    assert_int_equal(latency_bin(65 * kMicrosecond + 999), 64);  // 2 µs wide from 64 µs
    assert_int_equal(latency_bin(8191 * kMicrosecond), 287);
    assert_int_equal(latency_bin(8192 * kMicrosecond), kLatencyBins);  // late
    assert_int_equal(latency_bin(100 * kMillisecond), kLatencyBins);
    // contiguous, each value in the bin its edges name, each bin at most 1/32 of its edge wide
    for (std::size_t b = 0; b < kLatencyBins; ++b) {
        const double lo = latency_bin_lower_us(b), w = latency_bin_width_us(b);
        if (b + 1 < kLatencyBins) assert_true(latency_bin_lower_us(b + 1) == lo + w);
        assert_int_equal(latency_bin(static_cast<Nanos>(lo) * kMicrosecond), b);
        assert_int_equal(latency_bin(static_cast<Nanos>(lo + w) * kMicrosecond - 1), b);
        if (b >= 32) assert_true(w <= lo / 32.0);
    }
    assert_true(latency_bin_lower_us(kLatencyBins - 1) + latency_bin_width_us(kLatencyBins - 1) == kLatencyLateUs);
}

static void every_tick_is_counted_in_its_bin(void**) {
    LoopCounters c;
    const Nanos lat[] = {3 * kMicrosecond, 3 * kMicrosecond + 500, 40 * kMicrosecond, 9 * kMillisecond, -1};
    Nanos wake = 0;
    for (Nanos l : lat) c.on_tick(l, false, 0, wake += kMillisecond);
    assert_int_equal(c.latency_bins.n[3].load(), 2);
    assert_int_equal(c.latency_bins.n[latency_bin(40 * kMicrosecond)].load(), 1);
    assert_int_equal(c.latency_bins.n[0].load(), 1);
    assert_int_equal(c.latency_bins.late.load(), 1);
    std::uint64_t sum = c.latency_bins.late.load();
    for (const auto& n : c.latency_bins.n) sum += n.load();
    assert_int_equal(sum, c.ticks.load());
}

static void the_quantile_interpolates_inside_its_bin(void**) {
    std::vector<std::uint64_t> bins(kLatencyBins, 0);
    assert_true(latency_quantile_us(bins, 0, 0.99) == 0.0);  // no counts
    // 100 wake-ups, one in each 1 µs bin 0..31 and the rest in bin 40 (48..50 µs): p99 there
    for (std::size_t b = 0; b < 32; ++b) bins[b] = 1;
    bins[40] = 68;
    const double p99 = latency_quantile_us(bins, 0, 0.99);
    assert_true(p99 >= latency_bin_lower_us(40) && p99 < latency_bin_lower_us(40) + latency_bin_width_us(40));
    // rank 10 of 100 is the single count of bin 9: its middle
    assert_true(latency_quantile_us(bins, 0, 0.10) == 9.5);
    // the rank among the late ones: the late edge, not a bin's
    assert_true(latency_quantile_us(bins, 2, 0.99) == kLatencyLateUs);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_layout_is_log_linear),
        cmocka_unit_test(every_tick_is_counted_in_its_bin),
        cmocka_unit_test(the_quantile_interpolates_inside_its_bin),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
