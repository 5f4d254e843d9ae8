// bench-ring: teleop::ipc::SpscRing against boost::lockfree::spsc_queue, in the same run, with the
// same item type (std::uint64_t) and the same usable capacity, producer and consumer pinned to two
// CPUs. Four measurements (tools/bench-ring/harness.hpp), each repeated --runs times with the two
// queues alternating (so a burst of load from other processes hits both), reported as medians:
//   throughput        items/s through one ring, producer pushing as fast as it can, consumer popping;
//   batch throughput  the same with both queues' batch calls (up to 64 items per call);
//   1 kHz hand-off    ns from a push to its pop, one item every millisecond (3 runs);
//   round trip        ns per ping-pong: thread A pushes into ring 1, thread B pops it and pushes
//                     into ring 2, A pops the reply (the rigtorp SPSCQueue benchmark method).
// Prints `key: value` lines; the ratios are ours divided by boost's.
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "tools/bench-ring/harness.hpp"
#include "ipc/spsc_ring.hpp"
#include "rt/version.hpp"

namespace {

using namespace bench_ring;

// The 1-minute load average: on a shared machine it says how much the figures can be trusted.
double load_average() {
    double l = -1;
    if (FILE* f = std::fopen("/proc/loadavg", "r")) {
        if (std::fscanf(f, "%lf", &l) != 1) l = -1;
        std::fclose(f);
    }
    return l;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Options {
    int cpu_a = 0, cpu_b = 1;
    std::uint64_t runs = 15, items = 0, trips = 20'000, capacity = 0;  // 0: the default passes
};

// The reference pass is the rigtorp benchmark's setting: as many items as the ring holds, so the
// producer never waits for space (a big ring). The small-ring pass is the size teleop uses, where
// both sides keep meeting at the full/empty edges.
constexpr std::uint64_t kReferenceCapacity = 1u << 22;
constexpr std::uint64_t kSmallCapacity = 1024;
constexpr std::uint64_t kSmallItems = 1'000'000;

struct Samples {
    std::vector<double> ours_tp, boost_tp, ours_rtt, boost_rtt, ours_btp, boost_btp;
    std::vector<double> ours_push_fails, boost_push_fails, ours_pop_fails, boost_pop_fails;  // per item
    std::vector<double> ours_handoff_p50, boost_handoff_p50, ours_handoff_p99, boost_handoff_p99;
};

// One run = one measurement of each queue, back to back, the order alternating between runs,
// so a slow phase of the (shared, virtualised) machine lands on both queues alike.
template <std::size_t N>
Samples measure(const Options& o) {
    auto ours = std::make_unique<Ours<N>>();
    auto ours2 = std::make_unique<Ours<N>>();
    auto boost = std::make_unique<Boost<N>>();
    auto boost2 = std::make_unique<Boost<N>>();
    warm(*ours2, N);
    warm(*boost2, N);
    Samples s;
    for (std::uint64_t r = 0; r < o.runs; ++r) {
        for (int k = 0; k < 2; ++k) {
            if ((k == 0) == (r % 2 == 0)) {
                const Throughput t = throughput(ours.get(), N, o.items, o.cpu_a, o.cpu_b);
                s.ours_tp.push_back(t.items_per_s);
                s.ours_push_fails.push_back(t.push_fails_per_item);
                s.ours_pop_fails.push_back(t.pop_fails_per_item);
            } else {
                const Throughput t = throughput(boost.get(), N, o.items, o.cpu_a, o.cpu_b);
                s.boost_tp.push_back(t.items_per_s);
                s.boost_push_fails.push_back(t.push_fails_per_item);
                s.boost_pop_fails.push_back(t.pop_fails_per_item);
            }
        }
    }
    for (std::uint64_t r = 0; r < o.runs; ++r) {
        for (int k = 0; k < 2; ++k) {
            if ((k == 0) == (r % 2 == 0)) {
                s.ours_btp.push_back(throughput_batch(ours.get(), N, o.items, o.cpu_a, o.cpu_b));
            } else {
                s.boost_btp.push_back(throughput_batch(boost.get(), N, o.items, o.cpu_a, o.cpu_b));
            }
        }
    }
    // The hand-off at 1 kHz: a few runs of 200 items (0.2 s each) are enough for p50/p99.
    for (std::uint64_t r = 0; r < std::min<std::uint64_t>(o.runs, 3); ++r) {
        for (int k = 0; k < 2; ++k) {
            const bool ours_turn = (k == 0) == (r % 2 == 0);
            const std::vector<double> lat = ours_turn ? handoff_1khz(ours.get(), 200, o.cpu_a, o.cpu_b)
                                                      : handoff_1khz(boost.get(), 200, o.cpu_a, o.cpu_b);
            (ours_turn ? s.ours_handoff_p50 : s.boost_handoff_p50).push_back(lat[lat.size() / 2]);
            (ours_turn ? s.ours_handoff_p99 : s.boost_handoff_p99).push_back(lat[lat.size() * 99 / 100]);
        }
    }
    for (std::uint64_t r = 0; r < o.runs; ++r) {
        for (int k = 0; k < 2; ++k) {
            if ((k == 0) == (r % 2 == 0)) {
                s.ours_rtt.push_back(round_trip(ours.get(), ours2.get(), o.trips, o.cpu_a, o.cpu_b));
            } else {
                s.boost_rtt.push_back(round_trip(boost.get(), boost2.get(), o.trips, o.cpu_a, o.cpu_b));
            }
        }
    }
    return s;
}

std::vector<double> ratios(const std::vector<double>& a, const std::vector<double>& b) {
    std::vector<double> r;
    for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) r.push_back(a[i] / b[i]);
    return r;
}

void usage() {
    std::fprintf(stderr,
                 "usage: bench-ring [--cpus A,B] [--runs R] [--no-fifo] [--items N] [--trips N] [--capacity C]\n"
                 "  default: a reference pass (capacity 4194304, 4194304 items: the producer never\n"
                 "  waits, as in the rigtorp benchmark; its figures are the ring_*_ratio_vs_boost keys)\n"
                 "  and a small-ring pass (capacity 1024, 1000000 items; keys prefixed small_ring_)\n"
                 "  --cpus A,B     producer/ping CPU and consumer/echo CPU (default 0,1)\n"
                 "  --runs R       runs per queue and measurement, median reported (default 15)\n"
                 "  --items N      items per throughput run (with --capacity; default min(C, 1000000))\n"
                 "  --trips N      round trips per latency run (default 20000)\n"
                 "  --no-fifo      pinned threads only, not SCHED_FIFO (default: FIFO priority 1 when\n"
                 "                 permitted, so a thread is not descheduled in favour of other processes)\n"
                 "  --capacity C   one pass at 1024, 65536, 1048576 or 4194304 items, same for both queues\n");
}

bool parse_u64(const char* s, std::uint64_t& out) {
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0' || v == 0) return false;
    out = v;
    return true;
}

Samples run_pass(const Options& o) {
    switch (o.capacity) {
        case 1024: return measure<1024>(o);
        case 65536: return measure<65536>(o);
        case 1048576: return measure<1048576>(o);
        default: return measure<kReferenceCapacity>(o);
    }
}

void report(const char* prefix, const Options& o, const Samples& s) {
    const double tp_ours = median(s.ours_tp), tp_boost = median(s.boost_tp);
    const double rtt_ours = median(s.ours_rtt), rtt_boost = median(s.boost_rtt);
    std::printf("%scapacity: %llu\n", prefix, static_cast<unsigned long long>(o.capacity));
    std::printf("%sitems_per_run: %llu\n", prefix, static_cast<unsigned long long>(o.items));
    std::printf("%sring_throughput_items_per_s: %.4g\n", prefix, tp_ours);
    std::printf("%sboost_throughput_items_per_s: %.4g\n", prefix, tp_boost);
    // Failed calls per item moved (medians over the runs): which regime the runs were in.
    std::printf("%sring_push_fails_per_item: %.3g\n", prefix, median(s.ours_push_fails));
    std::printf("%sring_pop_fails_per_item: %.3g\n", prefix, median(s.ours_pop_fails));
    std::printf("%sboost_push_fails_per_item: %.3g\n", prefix, median(s.boost_push_fails));
    std::printf("%sboost_pop_fails_per_item: %.3g\n", prefix, median(s.boost_pop_fails));
    std::printf("%sring_batch_throughput_items_per_s: %.4g\n", prefix, median(s.ours_btp));
    std::printf("%sboost_batch_throughput_items_per_s: %.4g\n", prefix, median(s.boost_btp));
    std::printf("%sring_batch_throughput_ratio_vs_boost: %.3f\n", prefix, median(s.ours_btp) / median(s.boost_btp));
    std::printf("%sring_handoff_1khz_ns_p50: %.0f\n", prefix, median(s.ours_handoff_p50));
    std::printf("%sring_handoff_1khz_ns_p99: %.0f\n", prefix, median(s.ours_handoff_p99));
    std::printf("%sboost_handoff_1khz_ns_p50: %.0f\n", prefix, median(s.boost_handoff_p50));
    std::printf("%sboost_handoff_1khz_ns_p99: %.0f\n", prefix, median(s.boost_handoff_p99));
    std::printf("%sring_handoff_1khz_ratio_vs_boost: %.3f\n", prefix,
                median(s.ours_handoff_p50) / median(s.boost_handoff_p50));
    std::printf("%sring_rtt_ns: %.1f\n", prefix, rtt_ours);
    std::printf("%sboost_rtt_ns: %.1f\n", prefix, rtt_boost);
    // Median of the per-run ratios (each run's pair measured back to back): less sensitive to
    // slow phases of a shared machine than the ratio of the medians, printed for comparison.
    std::printf("%spaired_throughput_ratio_median: %.3f\n", prefix, median(ratios(s.ours_tp, s.boost_tp)));
    std::printf("%spaired_batch_throughput_ratio_median: %.3f\n", prefix, median(ratios(s.ours_btp, s.boost_btp)));
    std::printf("%spaired_rtt_ratio_median: %.3f\n", prefix, median(ratios(s.ours_rtt, s.boost_rtt)));
    {
        const auto list = [prefix](const char* key, const std::vector<double>& v) {
            std::printf("%s%s:", prefix, key);
            for (double x : v) std::printf(" %.3g", x);
            std::printf("\n");
        };
        list("runs_ring_throughput", s.ours_tp);
        list("runs_boost_throughput", s.boost_tp);
        list("runs_ring_pop_fails_per_item", s.ours_pop_fails);
        list("runs_boost_pop_fails_per_item", s.boost_pop_fails);
        list("runs_ring_batch_throughput", s.ours_btp);
        list("runs_boost_batch_throughput", s.boost_btp);
        list("runs_ring_rtt_ns", s.ours_rtt);
        list("runs_boost_rtt_ns", s.boost_rtt);
    }
    std::printf("%sring_throughput_ratio_vs_boost: %.3f\n", prefix, tp_ours / tp_boost);
    std::printf("%sring_rtt_ratio_vs_boost: %.3f\n", prefix, rtt_ours / rtt_boost);
}

}  // namespace

int main(int argc, char** argv) {
    if (teleop::answered_version(argc, argv, "bench-ring")) return 0;
    if (argc == 2 && std::string(argv[1]) == "--help") {
        usage();  // to stderr, as for a mistake; the exit code says it was asked for
        return 0;
    }
    Options o;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        const char* val = i + 1 < argc ? argv[i + 1] : nullptr;
        bool ok = val != nullptr;
        if (arg == "--cpus" && ok) {
            ok = std::sscanf(val, "%d,%d", &o.cpu_a, &o.cpu_b) == 2 && o.cpu_a >= 0 && o.cpu_b >= 0;
        } else if (arg == "--runs" && ok) {
            ok = parse_u64(val, o.runs);
        } else if (arg == "--items" && ok) {
            ok = parse_u64(val, o.items);
        } else if (arg == "--trips" && ok) {
            ok = parse_u64(val, o.trips) && o.trips >= 2;
        } else if (arg == "--verbose") {
            continue;  // every run is always printed; kept so older command lines still work
        } else if (arg == "--no-fifo") {
            g_use_fifo = false;
            continue;
        } else if (arg == "--capacity" && ok) {
            ok = parse_u64(val, o.capacity) && (o.capacity == 1024 || o.capacity == 65536 ||
                                                o.capacity == 1048576 || o.capacity == kReferenceCapacity);
        } else {
            ok = false;
        }
        if (!ok) {
            std::fprintf(stderr, "bench-ring: bad or incomplete option '%s'\n", arg.c_str());
            usage();
            return 2;
        }
        ++i;
    }
    const double load_before = load_average();
    std::printf("bench: ring\n");
    std::printf("item_type: uint64\n");
    std::printf("cpus: %d,%d\n", o.cpu_a, o.cpu_b);
    std::printf("hardware_threads: %u\n", std::thread::hardware_concurrency());
    std::printf("runs: %llu\n", static_cast<unsigned long long>(o.runs));
    std::printf("trips_per_run: %llu\n", static_cast<unsigned long long>(o.trips));
    if (o.capacity != 0) {
        if (o.items == 0) o.items = std::min<std::uint64_t>(o.capacity, kSmallItems);
        report("", o, run_pass(o));
    } else {
        Options ref = o, small = o;
        ref.capacity = kReferenceCapacity;
        ref.items = o.items != 0 ? o.items : kReferenceCapacity;
        small.capacity = kSmallCapacity;
        small.items = o.items != 0 ? o.items : kSmallItems;
        const Samples s_ref = run_pass(ref);
        const Samples s_small = run_pass(small);
        report("small_ring_", small, s_small);
        report("", ref, s_ref);  // last: the two ratio keys the issue asks for
    }
    std::printf("pinned: %s\n", g_pin_failures.load() == 0 ? "yes" : "no (pthread_setaffinity_np failed)");
    if (!g_use_fifo) {
        std::printf("sched: other (--no-fifo)\n");
    } else if (g_fifo_refusals.load() == 0 && g_pin_failures.load() == 0) {
        std::printf("sched: fifo 1\n");
    } else {
        std::printf("sched: other (SCHED_FIFO refused %d times: %s)\n", g_fifo_refusals.load(),
                    std::strerror(g_fifo_errno.load()));
    }
    std::printf("load_average_before_after: %.2f %.2f\n", load_before, load_average());
    return 0;
}
