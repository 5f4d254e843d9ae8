// bench-ring: teleop::ipc::SpscRing against boost::lockfree::spsc_queue, in the same run, with the
// same item type (std::uint64_t) and the same usable capacity, producer and consumer pinned to two
// CPUs. Two measurements, each repeated --runs times with the two queues alternating (so a burst
// of load from other processes hits both), reported as medians:
//   throughput  items/s through one ring, producer pushing as fast as it can, consumer popping;
//   round trip  ns per ping-pong: thread A pushes into ring 1, thread B pops it and pushes into
//               ring 2, A pops the reply (the rigtorp SPSCQueue benchmark method).
// Prints `key: value` lines; the two ratios are ours divided by boost's.
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <boost/lockfree/spsc_queue.hpp>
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

#include "ipc/spsc_ring.hpp"
#include "rt/version.hpp"

namespace {

using Item = std::uint64_t;

template <std::size_t N>
using Ours = teleop::ipc::SpscRing<Item, N>;
template <std::size_t N>
using Boost = boost::lockfree::spsc_queue<Item, boost::lockfree::capacity<N>>;

template <std::size_t N>
bool push(Ours<N>& q, Item v) { return q.try_push(v); }
template <std::size_t N>
bool pop(Ours<N>& q, Item& v) { return q.try_pop(v); }
template <std::size_t N>
bool push(Boost<N>& q, Item v) { return q.push(v); }
template <std::size_t N>
bool pop(Boost<N>& q, Item& v) { return q.pop(v); }

// Touches every slot once, single-threaded, so neither queue pays first-touch page faults inside
// a timed region (ours zero-fills its slots at construction, boost leaves them untouched).
template <class Q>
void warm(Q& q, std::size_t capacity) {
    Item v = 0;
    for (std::size_t i = 0; i < capacity; ++i) (void)push(q, i);
    while (pop(q, v)) {
    }
}

bool pin_to(int cpu) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    return pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0;
}

std::atomic<int> g_pin_failures{0};

void pin_or_count(int cpu) {
    if (!pin_to(cpu)) g_pin_failures.fetch_add(1, std::memory_order_relaxed);
}

using Clock = std::chrono::steady_clock;

// Items per second through one queue.
template <class Q>
double throughput(Q* q, std::size_t capacity, std::uint64_t items, int cpu_producer, int cpu_consumer) {
    warm(*q, capacity);
    // Own cache line for the start flag; the producer gets q and items by value, so its loop
    // never reads the consumer's stack (a harness-made false sharing that would skew one queue).
    alignas(64) std::atomic<int> ready{0};
    std::thread producer([q, items, cpu_producer, &ready] {
        pin_or_count(cpu_producer);
        ready.fetch_add(1);
        while (ready.load() != 2) {
        }
        for (Item i = 0; i < items; ++i) {
            while (!push(*q, i)) {
            }
        }
    });
    pin_or_count(cpu_consumer);
    ready.fetch_add(1);
    while (ready.load() != 2) {
    }
    const auto t0 = Clock::now();
    Item v = 0, expect = 0;
    while (expect < items) {
        if (!pop(*q, v)) continue;
        if (v != expect) {
            std::fprintf(stderr, "bench-ring: order broken (%llu != %llu)\n",
                         static_cast<unsigned long long>(v), static_cast<unsigned long long>(expect));
            std::exit(1);
        }
        ++expect;
    }
    const auto t1 = Clock::now();
    producer.join();
    return static_cast<double>(items) / std::chrono::duration<double>(t1 - t0).count();
}

// Nanoseconds per round trip over two queues.
template <class Q>
double round_trip(Q* ping, Q* pong, std::uint64_t trips, int cpu_a, int cpu_b) {
    std::thread echo([ping, pong, trips, cpu_b] {
        pin_or_count(cpu_b);
        Item v = 0;
        for (std::uint64_t i = 0; i < trips; ++i) {
            while (!pop(*ping, v)) {
            }
            while (!push(*pong, v)) {
            }
        }
    });
    pin_or_count(cpu_a);
    // Warm-up: both threads scheduled and pinned before the clock starts.
    Item v = 0;
    while (!push(*ping, 0)) {
    }
    while (!pop(*pong, v)) {
    }
    const auto t0 = Clock::now();
    for (std::uint64_t i = 1; i < trips; ++i) {
        while (!push(*ping, i)) {
        }
        while (!pop(*pong, v)) {
        }
    }
    const auto t1 = Clock::now();
    echo.join();
    return std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(trips - 1);
}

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
    bool verbose = false;
};

// The reference pass is the rigtorp benchmark's setting: as many items as the ring holds, so the
// producer never waits for space (a big ring). The small-ring pass is the size teleop uses, where
// both sides keep meeting at the full/empty edges.
constexpr std::uint64_t kReferenceCapacity = 1u << 22;
constexpr std::uint64_t kSmallCapacity = 1024;
constexpr std::uint64_t kSmallItems = 1'000'000;

struct Samples {
    std::vector<double> ours_tp, boost_tp, ours_rtt, boost_rtt;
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
                s.ours_tp.push_back(throughput(ours.get(), N, o.items, o.cpu_a, o.cpu_b));
            } else {
                s.boost_tp.push_back(throughput(boost.get(), N, o.items, o.cpu_a, o.cpu_b));
            }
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
                 "usage: bench-ring [--cpus A,B] [--runs R] [--items N] [--trips N] [--capacity C]\n"
                 "  default: a reference pass (capacity 4194304, 4194304 items: the producer never\n"
                 "  waits, as in the rigtorp benchmark; its figures are the ring_*_ratio_vs_boost keys)\n"
                 "  and a small-ring pass (capacity 1024, 1000000 items; keys prefixed small_ring_)\n"
                 "  --cpus A,B     producer/ping CPU and consumer/echo CPU (default 0,1)\n"
                 "  --runs R       runs per queue and measurement, median reported (default 15)\n"
                 "  --items N      items per throughput run (with --capacity; default min(C, 1000000))\n"
                 "  --trips N      round trips per latency run (default 20000)\n"
                 "  --verbose      also print every run's figures\n"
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
    std::printf("%sring_rtt_ns: %.1f\n", prefix, rtt_ours);
    std::printf("%sboost_rtt_ns: %.1f\n", prefix, rtt_boost);
    // Median of the per-run ratios (each run's pair measured back to back): less sensitive to
    // slow phases of a shared machine than the ratio of the medians, printed for comparison.
    std::printf("%spaired_throughput_ratio_median: %.3f\n", prefix, median(ratios(s.ours_tp, s.boost_tp)));
    std::printf("%spaired_rtt_ratio_median: %.3f\n", prefix, median(ratios(s.ours_rtt, s.boost_rtt)));
    if (o.verbose) {
        const auto list = [prefix](const char* key, const std::vector<double>& v) {
            std::printf("%s%s:", prefix, key);
            for (double x : v) std::printf(" %.3g", x);
            std::printf("\n");
        };
        list("runs_ring_throughput", s.ours_tp);
        list("runs_boost_throughput", s.boost_tp);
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
            o.verbose = true;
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
    std::printf("load_average_before_after: %.2f %.2f\n", load_before, load_average());
    return 0;
}
