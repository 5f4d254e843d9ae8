#include "rt/process.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <sched.h>
#include <sstream>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/utsname.h>
#include <unistd.h>
#include <vector>

namespace teleop::rt {
namespace {

constexpr int kCapIpcLock = 14;  // linux/capability.h
constexpr int kCapSysNice = 23;

std::uint64_t limit_of(int resource) {
    rlimit rl{};
    if (getrlimit(resource, &rl) != 0) return 0;
    return rl.rlim_cur == RLIM_INFINITY ? kUnlimited : static_cast<std::uint64_t>(rl.rlim_cur);
}

std::uint64_t effective_caps() {
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line)) {
        if (line.rfind("CapEff:", 0) == 0) return std::stoull(line.substr(7), nullptr, 16);
    }
    return 0;
}

std::string limit_text(std::uint64_t v, const char* unit) {
    if (v == kUnlimited) return "unlimited";
    return std::to_string(v) + unit;
}

}  // namespace

RtEnvironment probe_environment() {
    RtEnvironment env;
    std::ifstream rt("/sys/kernel/realtime");
    std::string value;
    if (!rt) {
        env.realtime_file = "missing";
    } else {
        rt >> value;
        env.realtime_file = value;
        env.preempt_rt = value == "1";
    }
    utsname u{};
    if (uname(&u) == 0) env.kernel = std::string(u.release) + " " + u.version;
    env.rtprio_limit = limit_of(RLIMIT_RTPRIO);
    env.memlock_limit = limit_of(RLIMIT_MEMLOCK);
    const std::uint64_t caps = effective_caps();
    env.cap_sys_nice = (caps >> kCapSysNice) & 1u;
    env.cap_ipc_lock = (caps >> kCapIpcLock) & 1u;
    const int fd = open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
    if (fd >= 0) {
        env.cpu_dma_latency_writable = true;
        close(fd);
    } else {
        env.cpu_dma_latency_error = std::strerror(errno);
    }
    env.fifo_max_priority = sched_get_priority_max(SCHED_FIFO);
    return env;
}

RtPlan plan_realtime(const RtEnvironment& env, const RtRequest& req, RtPolicy policy) {
    RtPlan plan;
    plan.policy = policy;
    std::vector<std::string> missing;
    // Priority 0 asks for SCHED_OTHER on purpose: fine for best effort, never enough to enforce.
    const bool other_requested = req.priority == 0 && policy == RtPolicy::kBestEffort;
    if (!other_requested && (req.priority < 1 || req.priority > env.fifo_max_priority)) {
        missing.push_back("SCHED_FIFO priority " + std::to_string(req.priority) + " is outside 1.." +
                          std::to_string(env.fifo_max_priority) + ": choose a priority in that range");
    }
    if (!env.preempt_rt) {
        missing.push_back("kernel " + env.kernel + " is not PREEMPT_RT (/sys/kernel/realtime: " +
                          env.realtime_file +
                          "): boot a PREEMPT_RT kernel (Debian 12: apt-get install linux-image-rt-amd64, "
                          "then reboot into it)");
    }
    const bool prio_valid = req.priority >= 1 && req.priority <= env.fifo_max_priority;
    const bool fifo_allowed =
        env.cap_sys_nice || (env.rtprio_limit != 0 && env.rtprio_limit >= static_cast<std::uint64_t>(req.priority));
    if (!other_requested && prio_valid && !fifo_allowed) {
        missing.push_back("SCHED_FIFO priority " + std::to_string(req.priority) +
                          " is not permitted (RLIMIT_RTPRIO is " + limit_text(env.rtprio_limit, "") +
                          ", CAP_SYS_NICE not held): add '@realtime - rtprio 99' to "
                          "/etc/security/limits.conf and log in again as a member of group realtime, "
                          "or grant CAP_SYS_NICE (setcap cap_sys_nice+ep <binary>)");
    }
    const bool memlock_ok = env.cap_ipc_lock || env.memlock_limit == kUnlimited ||
                            env.memlock_limit >= req.memlock_bytes;
    if (req.lock_memory && !memlock_ok) {
        missing.push_back("cannot lock " + std::to_string(req.memlock_bytes >> 20) +
                          " MiB of memory (RLIMIT_MEMLOCK is " + limit_text(env.memlock_limit, " bytes") +
                          ", CAP_IPC_LOCK not held): add '@realtime - memlock unlimited' to "
                          "/etc/security/limits.conf, or grant CAP_IPC_LOCK");
    }
    if (req.hold_cpu_dma_latency && !env.cpu_dma_latency_writable) {
        missing.push_back("cannot open /dev/cpu_dma_latency for writing (" + env.cpu_dma_latency_error +
                          "): run as root, or give the service's group the device (make install ships "
                          "/etc/udev/rules.d/99-teleop-cpu-dma-latency.rules: group teleop, mode 0660)");
    }
    plan.fifo = prio_valid && fifo_allowed;
    plan.priority = plan.fifo ? req.priority : 0;
    plan.lock_memory = req.lock_memory && memlock_ok;
    plan.memlock_bytes = req.memlock_bytes;
    plan.hold_cpu_dma_latency = req.hold_cpu_dma_latency && env.cpu_dma_latency_writable;
    if (missing.empty()) return plan;

    std::ostringstream msg;
    if (policy == RtPolicy::kEnforce) {
        plan.refused = true;
        msg << "real-time policy 'enforce' refuses to start, " << missing.size() << " requirement"
            << (missing.size() == 1 ? " is" : "s are") << " missing:";
    } else {
        msg << "real-time policy 'best effort' continues without:";
    }
    for (const auto& m : missing) msg << "\n  - " << m;
    if (policy == RtPolicy::kEnforce) {
        msg << "\n(or run with the best-effort policy, which does not guarantee deadlines)";
    } else {
        msg << "\n  running " << (plan.fifo ? "SCHED_FIFO " + std::to_string(plan.priority) : std::string("SCHED_OTHER"))
            << (plan.lock_memory ? ", memory locked" : ", memory not locked")
            << (plan.hold_cpu_dma_latency ? ", cpu_dma_latency 0" : "") << "; deadlines are not guaranteed";
    }
    plan.message = msg.str();
    return plan;
}

void prefault_stack(std::size_t bytes) {
    // A VLA-free variant: a fixed 8 KiB frame per level keeps each frame small and the compiler
    // from folding the writes away.
    constexpr std::size_t kChunk = 8192;
    volatile unsigned char frame[kChunk];
    for (std::size_t i = 0; i < kChunk; i += 64) frame[i] = 0;
    if (bytes > kChunk) prefault_stack(bytes - kChunk);
    frame[0] = frame[kChunk - 1];
}

RtProcess::RtProcess(const RtPlan& plan, std::FILE* warn) : plan_(plan) {
    if (plan.refused) {
        error_ = plan.message;
        return;
    }
    std::string extra;
    if (plan.lock_memory) {
        if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
            memory_locked_ = true;
        } else {
            extra += "\n  - mlockall(MCL_CURRENT|MCL_FUTURE) failed: " + std::string(std::strerror(errno));
        }
    }
    prefault_stack(64u << 10);
    if (plan.hold_cpu_dma_latency) {
        dma_fd_ = open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
        const std::int32_t target = 0;
        if (dma_fd_ < 0 || write(dma_fd_, &target, sizeof target) != static_cast<ssize_t>(sizeof target)) {
            extra += "\n  - writing 0 to /dev/cpu_dma_latency failed: " + std::string(std::strerror(errno));
            if (dma_fd_ >= 0) close(dma_fd_);
            dma_fd_ = -1;
        }
    }
    if (!extra.empty() && plan.policy == RtPolicy::kEnforce) {
        error_ = "real-time policy 'enforce' refuses to start:" + extra;
        if (memory_locked_) munlockall();
        memory_locked_ = false;
        return;
    }
    warning_ = plan.message;
    if (!extra.empty()) warning_ += (warning_.empty() ? "real-time policy 'best effort' continues without:" : "") + extra;
    if (!warning_.empty() && warn) std::fprintf(warn, "warning: %s\n", warning_.c_str());
}

RtProcess::~RtProcess() {
    if (dma_fd_ >= 0) close(dma_fd_);  // closing the fd drops the PM QoS request
    if (memory_locked_) munlockall();
}

}  // namespace teleop::rt
