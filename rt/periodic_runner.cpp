#include "rt/periodic_runner.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include "rt/clocks.hpp"

namespace teleop::rt {

struct PeriodicRunner::Loop {
    Loop(Step& s, const LoopConfig& c, PeriodicRunner& r)
        : step(s), config(c), latency(kMicrosecond, c.latency_bins, c.latency_bins),
          exec(c.exec_bin, c.exec_bins), runner(r) {}

    Step& step;
    LoopConfig config;
    Histogram latency;
    Histogram exec;
    LoopCounters counters;
    PeriodicRunner& runner;
    std::atomic<int> tid{0};
    std::atomic<bool> done{false};
    int priority = 0;
    pthread_t thread{};
    bool joinable = false;
    unsigned char* stack = nullptr;
    std::size_t stack_size = 0;

    static void* main(void* self) noexcept;
    void run() noexcept;
};

namespace {

// glibc carves the static TLS block out of a caller-supplied stack; under TSan that block alone
// is about 0.9 MiB, so sanitizer builds get the room on top of the configured stack.
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
constexpr std::size_t kTlsReserve = 2u << 20;
#else
constexpr std::size_t kTlsReserve = 64u << 10;
#endif

void sleep_until(Nanos t) noexcept {
    const timespec ts = to_timespec(t);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
}

std::string errno_text(int err) { return std::strerror(err); }

}  // namespace

void* PeriodicRunner::Loop::main(void* self) noexcept {
    static_cast<Loop*>(self)->run();
    return nullptr;
}

void PeriodicRunner::Loop::run() noexcept {
    tid.store(static_cast<int>(gettid()), std::memory_order_relaxed);
    runner.go_.wait(0, std::memory_order_acquire);
    const Nanos period = config.period;
    Nanos release = runner.start_time_.load(std::memory_order_relaxed) + config.phase;
    std::uint64_t cycle = 0;
    while (!runner.stop_.load(std::memory_order_relaxed)) {
        sleep_until(release);
        const Nanos wake = monotonic_now();
        const Nanos lat = wake - release;
        latency.record(lat, cycle);
        step.step(release);
        Nanos end = monotonic_now();
        Nanos busy = end - wake;
        if (config.after != nullptr) {  // the second release, on this thread (see LoopConfig)
            sleep_until(release + config.after_offset);
            const Nanos wake2 = monotonic_now();
            config.after->step(release + config.after_offset);
            end = monotonic_now();
            busy += end - wake2;  // the steps' time, not the sleep between them
        }
        exec.record(busy, cycle);
        Nanos next = release + period;
        const bool overran = end > next;
        std::uint64_t skipped = 0;
        if (overran) {  // skip ahead to the first release still in the future (see header)
            skipped = static_cast<std::uint64_t>((end - next) / period) + 1;
            next += static_cast<Nanos>(skipped) * period;
        }
        counters.on_tick(lat, overran, skipped, wake);
        release = next;
        if (++cycle == config.max_ticks) {
            if (config.ends_run) runner.stop_.store(true, std::memory_order_relaxed);
            break;
        }
    }
    done.store(true, std::memory_order_release);
}

PeriodicRunner::PeriodicRunner(const RtPlan& plan) : plan_(plan) {}

PeriodicRunner::~PeriodicRunner() {
    stop();
    join();
    for (auto& l : loops_) {
        if (l->stack) munmap(l->stack, l->stack_size);
    }
}

std::size_t PeriodicRunner::add(Step& step, const LoopConfig& config) {
    loops_.push_back(std::make_unique<Loop>(step, config, *this));
    return loops_.size() - 1;
}

std::string PeriodicRunner::start() {
    if (started_) return "periodic runner: start() called twice";
    if (plan_.refused) return plan_.message;
    started_ = true;
    const long page = sysconf(_SC_PAGESIZE);
    const long cpus = sysconf(_SC_NPROCESSORS_CONF);
    std::string error;
    for (auto& lp : loops_) {
        Loop& l = *lp;
        const LoopConfig& c = l.config;
        const std::string who = "loop '" + c.name + "': ";
        if (c.period <= 0) { error = who + "period must be positive"; break; }
        if (c.after != nullptr && (c.after_offset <= 0 || c.after_offset >= c.period)) {
            error = who + "after_offset " + std::to_string(c.after_offset) + " ns is outside the period (0, " +
                    std::to_string(c.period) + " ns)";
            break;
        }
        if (c.priority < 0 || (plan_.fifo && c.priority > plan_.priority)) {
            error = who + "priority " + std::to_string(c.priority) + " is outside 0.." +
                    std::to_string(plan_.priority) + " (the planned maximum)";
            break;
        }
        if (c.cpu >= cpus || c.cpu >= CPU_SETSIZE) {
            error = who + "CPU " + std::to_string(c.cpu) + " does not exist (this machine has " +
                    std::to_string(cpus) + ")";
            break;
        }
        // Own stack: one guard page, then stack_bytes (+ TLS room) touched now so the loop never faults on it.
        l.stack_size = static_cast<std::size_t>(page) + std::max<std::size_t>(c.stack_bytes, 64u << 10) + kTlsReserve;
        void* mem = mmap(nullptr, l.stack_size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_STACK, -1, 0);
        if (mem == MAP_FAILED) { error = who + "cannot map its stack: " + errno_text(errno); break; }
        l.stack = static_cast<unsigned char*>(mem);
        mprotect(l.stack, static_cast<std::size_t>(page), PROT_NONE);
        std::memset(l.stack + page, 0, l.stack_size - static_cast<std::size_t>(page));

        l.priority = plan_.fifo ? c.priority : 0;
        for (int attempt = 0; attempt < 2; ++attempt) {
            pthread_attr_t attr;
            pthread_attr_init(&attr);
            pthread_attr_setstack(&attr, l.stack + page, l.stack_size - static_cast<std::size_t>(page));
            pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
            sched_param sp{};
            sp.sched_priority = l.priority;
            pthread_attr_setschedpolicy(&attr, l.priority > 0 ? SCHED_FIFO : SCHED_OTHER);
            pthread_attr_setschedparam(&attr, &sp);
            if (c.cpu >= 0) {
                cpu_set_t set;
                CPU_ZERO(&set);
                CPU_SET(static_cast<std::size_t>(c.cpu), &set);
                pthread_attr_setaffinity_np(&attr, sizeof set, &set);
            }
            const int rc = pthread_create(&l.thread, &attr, &Loop::main, &l);
            pthread_attr_destroy(&attr);
            if (rc == 0) { l.joinable = true; break; }
            if (rc == EPERM && l.priority > 0 && plan_.policy == RtPolicy::kBestEffort && attempt == 0) {
                std::fprintf(stderr, "warning: %sSCHED_FIFO %d refused (%s); running SCHED_OTHER\n",
                             who.c_str(), l.priority, errno_text(rc).c_str());
                l.priority = 0;
                continue;
            }
            error = who + "cannot create its thread (" +
                    (l.priority > 0 ? "SCHED_FIFO " + std::to_string(l.priority) : std::string("SCHED_OTHER")) +
                    (c.cpu >= 0 ? ", CPU " + std::to_string(c.cpu) : std::string()) + "): " + errno_text(rc);
            break;
        }
        if (!error.empty()) break;
        pthread_setname_np(l.thread, c.name.substr(0, 15).c_str());
    }
    if (!error.empty()) stop_.store(true, std::memory_order_relaxed);
    // Release every loop at once; a little lead so the first release is not already in the past.
    start_time_.store(monotonic_now() + kMillisecond, std::memory_order_relaxed);
    go_.store(1, std::memory_order_release);
    go_.notify_all();
    if (!error.empty()) join();
    return error;
}

void PeriodicRunner::stop() noexcept { stop_.store(true, std::memory_order_relaxed); }

void PeriodicRunner::join() {
    if (started_ && go_.load(std::memory_order_relaxed) == 0) {  // never released: let them exit
        stop();
        go_.store(1, std::memory_order_release);
        go_.notify_all();
    }
    for (auto& l : loops_) {
        if (l->joinable) pthread_join(l->thread, nullptr);
        l->joinable = false;
    }
}

bool PeriodicRunner::finished() const {
    return std::all_of(loops_.begin(), loops_.end(),
                       [](const auto& l) { return !l->joinable || l->done.load(std::memory_order_acquire); });
}

const LoopConfig& PeriodicRunner::config(std::size_t i) const { return loops_.at(i)->config; }
const LoopCounters& PeriodicRunner::counters(std::size_t i) const { return loops_.at(i)->counters; }
int PeriodicRunner::tid(std::size_t i) const { return loops_.at(i)->tid.load(std::memory_order_relaxed); }
int PeriodicRunner::priority(std::size_t i) const { return loops_.at(i)->priority; }
const Histogram& PeriodicRunner::latency(std::size_t i) const { return loops_.at(i)->latency; }
const Histogram& PeriodicRunner::exec_time(std::size_t i) const { return loops_.at(i)->exec; }

}  // namespace teleop::rt
