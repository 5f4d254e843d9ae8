// Real-time process set-up, in two halves so the decision can be tested without the real kernel:
//   probe_environment()  reads what this machine offers (PREEMPT_RT, rlimits, capabilities, PM QoS);
//   plan_realtime()      decides, from that probe alone, what to apply under a policy;
//   RtProcess            applies the plan: mlockall, main-stack prefault, /dev/cpu_dma_latency
//                        held at 0 for its lifetime (RAII). Per-thread SCHED_FIFO priority, CPU
//                        affinity and stack prefault are applied by PeriodicRunner for its threads.
// Policies follow libfranka's kEnforce / kIgnore: enforce refuses to start and names every missing
// piece with its fix; best effort applies what is available, warns once, and runs SCHED_OTHER
// where SCHED_FIFO is not permitted.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

namespace teleop::rt {

enum class RtPolicy { kEnforce, kBestEffort };

struct RtRequest {
    int priority = 80;                          // highest SCHED_FIFO priority the process uses
    bool lock_memory = true;                    // mlockall(MCL_CURRENT | MCL_FUTURE)
    std::size_t memlock_bytes = 256u << 20;     // what must stay lockable without CAP_IPC_LOCK
    bool hold_cpu_dma_latency = true;           // write 0 to /dev/cpu_dma_latency, keep it open
};

inline constexpr std::uint64_t kUnlimited = ~std::uint64_t{0};

// What the machine offers. Tests build these by hand.
struct RtEnvironment {
    bool preempt_rt = false;
    std::string realtime_file;          // what /sys/kernel/realtime said ("1", "0", "missing")
    std::string kernel;                 // uname -r -v, for messages
    std::uint64_t rtprio_limit = 0;     // RLIMIT_RTPRIO soft limit (kUnlimited if infinite)
    std::uint64_t memlock_limit = 0;    // RLIMIT_MEMLOCK soft limit in bytes
    bool cap_sys_nice = false;          // effective capabilities of this process
    bool cap_ipc_lock = false;
    bool cpu_dma_latency_writable = false;
    std::string cpu_dma_latency_error;  // why not, e.g. "Permission denied"
    int fifo_max_priority = 99;
};

RtEnvironment probe_environment();

struct RtPlan {
    RtPolicy policy = RtPolicy::kBestEffort;
    bool refused = false;             // enforce only: do not start; `message` says why
    bool fifo = false;                // SCHED_FIFO permitted up to `priority`, else SCHED_OTHER
    int priority = 0;
    bool lock_memory = false;
    std::size_t memlock_bytes = 0;
    bool hold_cpu_dma_latency = false;
    std::string message;              // refusal, or the best-effort warning; empty if nothing missing
};

RtPlan plan_realtime(const RtEnvironment& env, const RtRequest& request, RtPolicy policy);

class RtProcess {
public:
    // Applies `plan` (unless refused). A step that fails although the probe allowed it is an error
    // under enforce and one more warning under best effort. The warning, if any, is written once
    // to `warn` (nullptr: silent; read it from warning()).
    explicit RtProcess(const RtPlan& plan, std::FILE* warn = stderr);
    ~RtProcess();
    RtProcess(const RtProcess&) = delete;
    RtProcess& operator=(const RtProcess&) = delete;

    bool ok() const { return error_.empty(); }
    const std::string& error() const { return error_; }
    const std::string& warning() const { return warning_; }
    const RtPlan& plan() const { return plan_; }
    bool memory_locked() const { return memory_locked_; }
    bool cpu_dma_latency_held() const { return dma_fd_ >= 0; }

private:
    RtPlan plan_;
    std::string error_;
    std::string warning_;
    bool memory_locked_ = false;
    int dma_fd_ = -1;
};

// Touches `bytes` of the calling thread's stack so later deep calls do not fault.
void prefault_stack(std::size_t bytes);

}  // namespace teleop::rt
