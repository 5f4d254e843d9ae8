// bench-ring's measurements, each for either queue (ours or boost's, through the overloads
// below): throughput item by item and with the batch calls, the one-item hand-off at 1 kHz, and
// the ping-pong round trip. main.cpp runs them in alternating order and reports.
#pragma once

#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <boost/lockfree/spsc_queue.hpp>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include "ipc/spsc_ring.hpp"
#include "tools/bench-ring/realtime.hpp"

namespace bench_ring {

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

// The batch calls of both: one index update per batch (boost's push(const T*, n), pop(T*, n)).
template <std::size_t N>
std::size_t push_n(Ours<N>& q, const Item* v, std::size_t n) { return q.try_push_n(v, n); }
template <std::size_t N>
std::size_t pop_n(Ours<N>& q, Item* v, std::size_t n) { return q.try_pop_n(v, n); }
template <std::size_t N>
std::size_t push_n(Boost<N>& q, const Item* v, std::size_t n) { return q.push(v, n); }
template <std::size_t N>
std::size_t pop_n(Boost<N>& q, Item* v, std::size_t n) { return q.pop(v, n); }
constexpr std::size_t kBatch = 64;  // items per batch call: 8 cache lines of uint64

// Touches every slot once, single-threaded, so neither queue pays first-touch page faults inside
// a timed region (ours zero-fills its slots at construction, boost leaves them untouched).
template <class Q>
void warm(Q& q, std::size_t capacity) {
    Item v = 0;
    for (std::size_t i = 0; i < capacity; ++i) (void)push(q, i);
    while (pop(q, v)) {
    }
}

using Clock = std::chrono::steady_clock;

// One item-by-item throughput run: items per second, and how often each side found its queue
// full (push) or empty (pop) per item moved. The counts say which regime a run was in: a few
// failures per item mean both threads ran side by side; tens to hundreds mean one of them was
// descheduled (time-sliced with other processes) while the other spun, so the run measured the
// scheduler, not the queue.
struct Throughput {
    double items_per_s = 0;
    double push_fails_per_item = 0;
    double pop_fails_per_item = 0;
};

template <class Q>
Throughput throughput(Q* q, std::size_t capacity, std::uint64_t items, int cpu_producer, int cpu_consumer) {
    warm(*q, capacity);
    // Own cache line for the start flag; the producer gets q and items by value, so its loop
    // never reads the consumer's stack (a harness-made false sharing that would skew one queue).
    // Its failure count is a register in its loop, stored once after it (to its own line).
    Start start;
    alignas(64) std::uint64_t push_fails = 0;
    std::thread producer([q, items, cpu_producer, &start, &push_fails] {
        RealtimeScope rt(cpu_producer);
        start.spawned_thread(rt);
        std::uint64_t fails = 0;
        for (Item i = 0; i < items; ++i) {
            while (!push(*q, i)) ++fails;
        }
        push_fails = fails;
    });
    RealtimeScope rt(cpu_consumer);
    start.main_thread(rt);
    const auto t0 = Clock::now();
    Item v = 0, expect = 0;
    std::uint64_t pop_fails = 0;
    while (expect < items) {
        if (!pop(*q, v)) {
            ++pop_fails;
            continue;
        }
        if (v != expect) {
            std::fprintf(stderr, "bench-ring: order broken (%llu != %llu)\n",
                         static_cast<unsigned long long>(v), static_cast<unsigned long long>(expect));
            std::exit(1);
        }
        ++expect;
    }
    const auto t1 = Clock::now();
    producer.join();
    const double n = static_cast<double>(items);
    return {n / std::chrono::duration<double>(t1 - t0).count(), static_cast<double>(push_fails) / n,
            static_cast<double>(pop_fails) / n};
}

// Items per second with the batch calls on both sides (up to kBatch items per call).
template <class Q>
double throughput_batch(Q* q, std::size_t capacity, std::uint64_t items, int cpu_producer, int cpu_consumer) {
    warm(*q, capacity);
    Start start;
    std::thread producer([q, items, cpu_producer, &start] {
        RealtimeScope rt(cpu_producer);
        start.spawned_thread(rt);
        Item buf[kBatch];
        for (Item i = 0; i < items;) {
            const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(kBatch, items - i));
            for (std::size_t k = 0; k < n; ++k) buf[k] = i + k;
            std::size_t done = 0;
            while (done < n) done += push_n(*q, buf + done, n - done);
            i += n;
        }
    });
    RealtimeScope rt(cpu_consumer);
    start.main_thread(rt);
    const auto t0 = Clock::now();
    Item buf[kBatch], expect = 0;
    while (expect < items) {
        const std::size_t n = pop_n(*q, buf, kBatch);
        for (std::size_t k = 0; k < n; ++k, ++expect)
            if (buf[k] != expect) {
                std::fprintf(stderr, "bench-ring: batch order broken\n");
                std::exit(1);
            }
    }
    const auto t1 = Clock::now();
    producer.join();
    return static_cast<double>(items) / std::chrono::duration<double>(t1 - t0).count();
}

inline std::uint64_t mono_ns() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000u + static_cast<std::uint64_t>(ts.tv_nsec);
}

// One item every millisecond (the loops' rate), the consumer spinning on try_pop: ns from the
// push to the pop that returns it, each item carrying its push time. Returns the sorted samples.
template <class Q>
std::vector<double> handoff_1khz(Q* q, int items, int cpu_producer, int cpu_consumer) {
    Start start;
    std::thread producer([q, items, cpu_producer, &start] {
        RealtimeScope rt(cpu_producer);
        start.spawned_thread(rt);
        timespec next{};
        clock_gettime(CLOCK_MONOTONIC, &next);
        for (int i = 0; i < items; ++i) {
            next.tv_nsec += 1'000'000;
            if (next.tv_nsec >= 1'000'000'000) {
                next.tv_nsec -= 1'000'000'000;
                ++next.tv_sec;
            }
            clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
            while (!push(*q, mono_ns())) {
            }
        }
    });
    std::vector<double> lat;
    lat.reserve(static_cast<std::size_t>(items));
    RealtimeScope rt(cpu_consumer);
    start.main_thread(rt);
    Item v = 0;
    while (static_cast<int>(lat.size()) < items) {
        if (pop(*q, v)) lat.push_back(static_cast<double>(mono_ns() - v));
    }
    producer.join();
    std::sort(lat.begin(), lat.end());
    return lat;
}

// Nanoseconds per round trip over two queues.
template <class Q>
double round_trip(Q* ping, Q* pong, std::uint64_t trips, int cpu_a, int cpu_b) {
    Start start;
    std::thread echo([ping, pong, trips, cpu_b, &start] {
        RealtimeScope rt(cpu_b);
        start.spawned_thread(rt);
        Item v = 0;
        for (std::uint64_t i = 0; i < trips; ++i) {
            while (!pop(*ping, v)) {
            }
            while (!push(*pong, v)) {
            }
        }
    });
    RealtimeScope rt(cpu_a);
    start.main_thread(rt);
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

}  // namespace bench_ring
