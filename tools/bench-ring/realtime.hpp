// bench-ring's thread placement: every measuring thread is pinned to its CPU and, when the process
// may (root or CAP_SYS_NICE), runs SCHED_FIFO for the duration of one measurement. On a shared
// machine an ordinary thread is time-sliced with other people's compilers; one side of a ring then
// spins through a whole time slice while the other is off its CPU, and the run measures the
// scheduler, not the queue. FIFO priority 1 is above every SCHED_OTHER task, so both threads keep
// their CPUs. The kernel's RT throttling (sched_rt_runtime_us = 0.95 s per 1 s period) would stop
// both for the rest of a period once they had spun that long, which back-to-back measurements can
// add up to: so each FIFO stretch is followed by a sleep of 1/8 of its length as an ordinary
// thread (RT share <= 8/9 in any period), outside every timed region.
//
// The scope restores the thread's previous policy and affinity when it ends, so the main thread,
// which is the consumer in every measurement, creates the next producer as an ordinary, unpinned
// thread: a FIFO thread pinned to CPU b that spawned a thread inheriting both could spin on CPU b
// waiting for it while it never gets CPU b to move to CPU a.
#pragma once

#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace bench_ring {

inline bool g_use_fifo = true;  // --no-fifo clears it
inline std::atomic<int> g_pin_failures{0};
inline std::atomic<int> g_fifo_refusals{0};
inline std::atomic<int> g_fifo_errno{0};

// Pins the calling thread at construction; raise() then makes it SCHED_FIFO (only if pinning
// worked: two FIFO spinners of one priority that share a CPU would never let each other run).
class RealtimeScope {
public:
    explicit RealtimeScope(int cpu) {
        pthread_t self = pthread_self();
        saved_affinity_ok_ = pthread_getaffinity_np(self, sizeof saved_affinity_, &saved_affinity_) == 0;
        pthread_getschedparam(self, &saved_policy_, &saved_param_);
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(cpu, &set);
        if (pthread_setaffinity_np(self, sizeof set, &set) != 0) {
            g_pin_failures.fetch_add(1, std::memory_order_relaxed);
            return;
        }
        pinned_ = true;
    }
    void raise() {
        if (!pinned_ || !g_use_fifo || fifo_) return;
        sched_param p{};
        p.sched_priority = 1;
        const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
        if (rc != 0) {
            g_fifo_refusals.fetch_add(1, std::memory_order_relaxed);
            g_fifo_errno.store(rc, std::memory_order_relaxed);
        } else {
            fifo_ = true;
            fifo_since_ = std::chrono::steady_clock::now();
        }
    }
    ~RealtimeScope() {
        pthread_t self = pthread_self();
        if (fifo_) pthread_setschedparam(self, saved_policy_, &saved_param_);
        if (saved_affinity_ok_) pthread_setaffinity_np(self, sizeof saved_affinity_, &saved_affinity_);
        if (fifo_) std::this_thread::sleep_for((std::chrono::steady_clock::now() - fifo_since_) / 8);
    }
    RealtimeScope(const RealtimeScope&) = delete;
    RealtimeScope& operator=(const RealtimeScope&) = delete;

private:
    cpu_set_t saved_affinity_{};
    bool saved_affinity_ok_ = false;
    int saved_policy_ = SCHED_OTHER;
    sched_param saved_param_{};
    bool pinned_ = false;
    bool fifo_ = false;
    std::chrono::steady_clock::time_point fifo_since_{};
};

// The start of one two-thread measurement. The spawned thread pins itself, goes FIFO and arrives;
// the main thread pins itself, waits (yielding, still an ordinary thread) until the other has
// arrived, and only then goes FIFO: so neither spins at FIFO priority on a CPU the other still
// needs to run on. Both leave holding their CPUs.
class Start {
public:
    void spawned_thread(RealtimeScope& rt) {
        rt.raise();
        ready_.fetch_add(1);
        while (ready_.load() != 2) {
        }
    }
    void main_thread(RealtimeScope& rt) {
        while (ready_.load() != 1) sched_yield();
        rt.raise();
        ready_.fetch_add(1);
    }

private:
    alignas(64) std::atomic<int> ready_{0};  // its own line: the measured loops never share it
};

}  // namespace bench_ring
