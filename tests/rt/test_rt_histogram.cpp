// Histogram binning, overflow, statistics and quantiles; the cyclictest text format written and
// read back, and the parser's refusal of layouts cyclictest would not print.
#include <string>

#include "rt/cyclictest_format.hpp"
#include "rt/histogram.hpp"

#include "tests/support/cmocka.hpp"  // last: cmocka.h defines macros such as fail()

using namespace teleop::rt;

static void bins_are_floor_of_microseconds(void**) {
    Histogram h(kMicrosecond, 10, 4);
    h.record(0, 0);
    h.record(999, 1);
    h.record(1000, 2);
    h.record(1999, 3);
    h.record(-5, 4);  // a clock oddity lands in bin 0, not out of bounds
    h.record(9999, 5);
    assert_int_equal(h.bins()[0], 3);
    assert_int_equal(h.bins()[1], 2);
    assert_int_equal(h.bins()[9], 1);
    assert_int_equal(h.count(), 6);
    assert_int_equal(h.overflows(), 0);
    assert_int_equal(h.min(), -5);
    assert_int_equal(h.max(), 9999);
}

static void overflow_counts_and_records_cycles(void**) {
    Histogram h(kMicrosecond, 10, 3);
    h.record(10'000, 7);  // exactly bins * width: first value out of range
    h.record(50'000, 8);
    h.record(5'000, 9);
    h.record(1'000'000, 10);
    h.record(20'000, 11);
    assert_int_equal(h.overflows(), 4);
    assert_int_equal(h.in_range(), 1);
    assert_int_equal(h.count(), 5);
    assert_int_equal(h.overflow_cycles().size(), 3);  // capped at overflow_records
    assert_int_equal(h.overflow_cycles()[0], 7);
    assert_int_equal(h.overflow_cycles()[2], 10);
    assert_int_equal(h.max(), 1'000'000);
    h.reset();
    assert_int_equal(h.count(), 0);
    assert_int_equal(h.overflows(), 0);
    assert_int_equal(h.overflow_cycles().size(), 0);
    assert_int_equal(h.bins()[5], 0);
}

static void mean_and_quantiles(void**) {
    Histogram h(kMicrosecond, 100);
    for (int i = 0; i < 100; ++i) h.record(i * kMicrosecond + 500, static_cast<std::uint64_t>(i));
    assert_true(h.mean() == 50'000.0);
    assert_int_equal(h.quantile(0.5), 49 * kMicrosecond);   // rank 50 -> bin 49
    assert_int_equal(h.quantile(0.99), 98 * kMicrosecond);  // rank 99 -> bin 98
    assert_int_equal(h.quantile(1.0), 99 * kMicrosecond);
    h.record(500 * kMicrosecond, 100);  // one overflow: the top quantile is the true max
    assert_int_equal(h.quantile(1.0), 500 * kMicrosecond);
    const std::uint64_t bins[] = {0, 5, 0, 5};
    assert_int_equal(quantile_bin(bins, 0, 0.5), 1);
    assert_int_equal(quantile_bin(bins, 0, 0.51), 3);
    assert_int_equal(quantile_bin(bins, 10, 0.51), 4);  // in the overflow
}

static ThreadLatency sample_thread(int tid) {
    Histogram h(kMicrosecond, 5, 5);
    const Nanos values[] = {1'200, 2'900, 2'100, 7'000, 8'000, 3'000};
    std::uint64_t cycle = 0;
    for (Nanos v : values) h.record(v, cycle++);
    return thread_latency(h, 3'000, tid, 80, kMillisecond);
}

static void format_round_trips_through_the_parser(void**) {
    const std::vector<ThreadLatency> threads = {sample_thread(1234), sample_thread(99999)};
    std::string text = "# /dev/cpu_dma_latency set to 0us\n";
    text += format_summary_line(0, threads[0]) + "\n" + format_summary_line(1, threads[1]) + "\n";
    text += format_histogram(threads);
    assert_string_equal(format_summary_line(0, threads[0]).c_str(),
                        "T: 0 ( 1234) P:80 I:1000 C:      6 Min:      1 Act:    3 Avg:    4 Max:       8");
    assert_true(text.find("000002 000002\t000002\n") != std::string::npos);
    assert_true(text.find("# Total: 000000004 000000004\n") != std::string::npos);
    assert_true(text.find("# Thread 1: 00003 00004\n") != std::string::npos);
    LatencyOutput out;
    const std::string err = parse_latency_output(text, out);
    assert_string_equal(err.c_str(), "");
    assert_true(out.has_summary && out.has_histogram);
    assert_int_equal(out.threads.size(), 2);
    assert_int_equal(out.threads[1].tid, 99999);
    assert_int_equal(out.threads[0].cycles, 6);
    assert_int_equal(out.threads[0].total, 4);
    assert_int_equal(out.threads[0].overflows, 2);
    assert_int_equal(out.threads[0].bins.size(), 5);
    assert_int_equal(out.threads[0].bins[2], 2);
    assert_int_equal(out.threads[0].max_us, 8);
    assert_int_equal(out.threads[1].overflow_cycles.size(), 2);
}

static void overflow_list_with_others_tail(void**) {
    Histogram h(kMicrosecond, 2, 2);
    for (std::uint64_t c = 0; c < 7; ++c) h.record(5'000, c);
    const ThreadLatency t = thread_latency(h, 5'000, 1, 80, kMillisecond);
    const std::string text = format_histogram({t});
    assert_true(text.find("# Thread 0: 00000 00001 # 00005 others\n") != std::string::npos);
    LatencyOutput out;
    assert_string_equal(parse_latency_output(text, out).c_str(), "");
    assert_int_equal(out.threads[0].overflow_others, 5);
}

static void parser_rejects_other_layouts(void**) {
    LatencyOutput out;
    const char* bad[] = {
        "T: 0 (1234) P:80 I:1000 C:      6 Min:      1 Act:    3 Avg:    4 Max:       8\n",  // tid width
        "T: 0 ( 1234) P:80 I:1000 C: 6 Min: 1 Act: 3 Avg: 4 Max: 8\n",
        "# Histogram\n000000 000001\n000002 000000\n",                 // bins not consecutive
        "# Histogram\n000000 1\n",                                     // count not 6 wide
        "# Histogram\n000000 000001\n# Total: 1\n",                    // total not 9 wide
        "# Histogram\n000000 000001\n# Total: 000000001 000000001\n",  // two columns for one thread
        "# Histogram\n000000 000001\n# Total: 000000001\n",            // no overflow list
        "hello\n",
        "",
    };
    for (const char* text : bad) {
        const std::string err = parse_latency_output(text, out);
        if (err.empty()) fail_msg("parser accepted: %s", text);
    }
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(bins_are_floor_of_microseconds),
        cmocka_unit_test(overflow_counts_and_records_cycles),
        cmocka_unit_test(mean_and_quantiles),
        cmocka_unit_test(format_round_trips_through_the_parser),
        cmocka_unit_test(overflow_list_with_others_tail),
        cmocka_unit_test(parser_rejects_other_layouts),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
