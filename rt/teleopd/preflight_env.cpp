// The pre-flight's environment lines: PREEMPT_RT, RLIMIT_RTPRIO, RLIMIT_MEMLOCK, the loops' CPUs
// (exist: FIX; isolated: a warning, the loops run without it), /dev/cpu_dma_latency.
#include <cstdlib>
#include <fstream>
#include <set>
#include <string>

#include "rt/cpu_list.hpp"
#include "rt/process.hpp"
#include "rt/teleopd/preflight_report.hpp"

namespace teleop::teleopd {
namespace {

std::string first_line(const char* path) {
    std::ifstream f(path);
    std::string s;
    if (f) std::getline(f, s);
    return s;
}

std::string limit_text(std::uint64_t v) { return v == rt::kUnlimited ? "unlimited" : std::to_string(v); }

void check_cpus(PreflightReport& r) {
    const config::RtSettings& rt = r.cfg().rt;
    const std::set<int> online = rt::cpu_list(first_line("/sys/devices/system/cpu/online"));
    const std::set<int> isolated = rt::cpu_list(first_line("/sys/devices/system/cpu/isolated"));
    const std::set<int> nohz = rt::cpu_list(first_line("/sys/devices/system/cpu/nohz_full"));
    for (const auto& [key, l] : {std::pair{"rt.io", rt.io}, std::pair{"rt.link", rt.link}, std::pair{"rt.estimator", rt.estimator}}) {
        const std::string what = std::string(key) + ".cpu";
        if (l.cpu < 0) {
            r.line(true, what, "any CPU (not pinned)", key);
            continue;
        }
        const std::string cpu = "CPU " + std::to_string(l.cpu);
        if (online.count(l.cpu) == 0) {
            r.line(false, what, cpu + " does not exist or is offline (online: " + first_line("/sys/devices/system/cpu/online") + ")", key);
        } else if (isolated.count(l.cpu) == 0 && nohz.count(l.cpu) == 0) {
            r.warn(what, cpu + " is not isolated (neither isolcpus nor nohz_full; docs/deploy.md step 1); the loop runs, "
                             "sharing it with everything else", key);
        } else {
            r.line(true, what, cpu + (isolated.count(l.cpu) ? " isolated (isolcpus)" : "") + (nohz.count(l.cpu) ? " nohz_full" : ""),
                   key);
        }
    }
}

// --as-unit: what the installed unit grants instead of what this process has.
void apply_unit(const PreflightReport& r, rt::RtEnvironment* env) {
    const config::TeleopConfig& cfg = r.cfg();
    const auto limit = [](const std::string& v) -> std::uint64_t {
        if (v == "infinity") return rt::kUnlimited;
        return v.empty() ? 0 : std::strtoull(v.c_str(), nullptr, 10);
    };
    env->rtprio_limit = limit(unit_setting(cfg, "LimitRTPRIO"));
    env->memlock_limit = limit(unit_setting(cfg, "LimitMEMLOCK"));
    const std::string caps = unit_setting(cfg, "AmbientCapabilities");
    env->cap_sys_nice = caps.find("CAP_SYS_NICE") != std::string::npos;
    env->cap_ipc_lock = caps.find("CAP_IPC_LOCK") != std::string::npos;
    env->cpu_dma_latency_error = unit_user_may(r, "/dev/cpu_dma_latency", 2);
    env->cpu_dma_latency_writable = env->cpu_dma_latency_error.empty();
}

}  // namespace

void check_environment(PreflightReport& r) {
    const config::TeleopConfig& cfg = r.cfg();
    rt::RtEnvironment env = rt::probe_environment();
    if (r.as_unit()) apply_unit(r, &env);
    r.soft(env.preempt_rt, "PREEMPT_RT",
           env.preempt_rt ? "kernel " + env.kernel
                          : "not a PREEMPT_RT kernel (/sys/kernel/realtime: " + env.realtime_file +
                                "); install linux-image-rt-amd64 and boot it",
           "rt.policy");
    int prio = 0;
    const char* prio_key = "rt.io";
    for (const auto& [key, l] : {std::pair{"rt.io", cfg.rt.io}, std::pair{"rt.link", cfg.rt.link}, std::pair{"rt.estimator", cfg.rt.estimator}})
        if (l.priority > prio) { prio = l.priority; prio_key = key; }
    const bool rtprio_ok = env.cap_sys_nice || env.rtprio_limit >= static_cast<std::uint64_t>(prio);
    r.line(rtprio_ok, "RLIMIT_RTPRIO",
           rtprio_ok ? limit_text(env.rtprio_limit) + (env.cap_sys_nice ? " (CAP_SYS_NICE)" : "")
                     : limit_text(env.rtprio_limit) + " < " + std::to_string(prio) +
                           " and no CAP_SYS_NICE; run the check as the unit does (docs/deploy.md, pre-flight), or set "
                           "LimitRTPRIO=" + std::to_string(prio) + " in the unit",
           prio_key);
    const std::uint64_t need = 256ull << 20;
    const bool memlock_ok = !cfg.rt.lock_memory || env.cap_ipc_lock || env.memlock_limit >= need;
    r.line(memlock_ok, "RLIMIT_MEMLOCK",
           memlock_ok ? limit_text(env.memlock_limit) + (env.cap_ipc_lock ? " (CAP_IPC_LOCK)" : "")
                      : limit_text(env.memlock_limit) + " bytes and no CAP_IPC_LOCK; run the check as the unit does, or "
                                                        "set LimitMEMLOCK=infinity in the unit",
           "rt.lock_memory");
    check_cpus(r);
    r.soft(env.cpu_dma_latency_writable, "cpu_dma_latency",
           env.cpu_dma_latency_writable
               ? "/dev/cpu_dma_latency writable (held at 0 while running)"
               : "/dev/cpu_dma_latency: " + env.cpu_dma_latency_error +
                     "; group teleop gets it from /etc/udev/rules.d/99-teleop-cpu-dma-latency.rules (make install): "
                     "udevadm control --reload && udevadm trigger /dev/cpu_dma_latency",
           "rt.policy");
}

}  // namespace teleop::teleopd
