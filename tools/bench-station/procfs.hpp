// What bench-station reads of the processes it runs from /proc: CPU time, each thread's scheduling
// and CPU affinity as the kernel applies them, whether memory is locked; and the machine's load,
// for the report.
#pragma once

#include <dirent.h>
#include <sys/types.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace bench_station {

inline double now_s() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

inline std::string slurp(const std::string& path) {
    std::ifstream in(path);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

// The fields of a /proc/.../stat line after the command, numbered as proc(5) numbers them (3 on).
inline std::vector<std::string> stat_fields(const std::string& path) {
    const std::string s = slurp(path);
    const std::size_t close = s.rfind(')');
    std::vector<std::string> f(3);
    if (close == std::string::npos) return f;
    std::istringstream rest(s.substr(close + 2));
    for (std::string x; rest >> x;) f.push_back(x);
    return f;
}

// utime + stime of a process (every thread), in seconds.
inline double cpu_seconds(pid_t pid) {
    const auto f = stat_fields("/proc/" + std::to_string(pid) + "/stat");
    if (f.size() <= 15) return 0;
    return static_cast<double>(std::atol(f[14].c_str()) + std::atol(f[15].c_str())) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// The CPUs a thread (or process) may run on, as the kernel lists them: "1", "0-1".
inline std::string cpus_allowed(const std::string& proc_dir) {
    std::istringstream in(slurp(proc_dir + "/status"));
    for (std::string line; std::getline(in, line);)
        if (line.rfind("Cpus_allowed_list:", 0) == 0) {
            const std::size_t v = line.find_first_not_of(" \t", 18);
            return v == std::string::npos ? "?" : line.substr(v);
        }
    return "?";
}

// "falcon-io FIFO 90 cpus 1, ..., chores OTHER cpus 0": every thread but the main one.
inline std::string loops_sched(pid_t pid) {
    const std::string dir = "/proc/" + std::to_string(pid) + "/task";
    std::map<long, std::string> by_tid;
    if (DIR* d = opendir(dir.c_str())) {
        while (const dirent* e = readdir(d)) {
            const long tid = std::atol(e->d_name);
            if (tid <= 0 || tid == pid) continue;
            std::string comm = slurp(dir + "/" + e->d_name + "/comm");
            if (!comm.empty() && comm.back() == '\n') comm.pop_back();
            const auto f = stat_fields(dir + "/" + e->d_name + "/stat");
            const int policy = f.size() > 41 ? std::atoi(f[41].c_str()) : -1;
            const char* names[] = {"OTHER", "FIFO", "RR", "BATCH", "?", "IDLE", "DEADLINE"};
            std::string p = policy >= 0 && policy <= 6 ? names[policy] : "?";
            if (policy == 1 || policy == 2) p += " " + f[40];
            by_tid[tid] = comm + " " + p + " cpus " + cpus_allowed(dir + "/" + e->d_name);
        }
        closedir(d);
    }
    std::string out;
    for (const auto& [tid, text] : by_tid) out += (out.empty() ? "" : ", ") + text;
    return out.empty() ? "unknown" : out;
}

// "yes (78220 kB)" when the process holds locked memory (mlockall), else "NO".
inline std::string memory_locked(pid_t pid) {
    std::istringstream in(slurp("/proc/" + std::to_string(pid) + "/status"));
    for (std::string line; std::getline(in, line);)
        if (line.rfind("VmLck:", 0) == 0) {
            const long kb = std::atol(line.c_str() + 6);
            return kb > 0 ? "yes (" + std::to_string(kb) + " kB)" : "NO";
        }
    return "unknown";
}

// SCHED_FIFO/RR threads of processes other than `mine`: others' real-time loops compete with ours.
inline int other_rt_threads(const std::vector<pid_t>& mine) {
    int n = 0;
    if (DIR* d = opendir("/proc")) {
        while (const dirent* e = readdir(d)) {
            const long pid = std::atol(e->d_name);
            if (pid <= 0 || std::find(mine.begin(), mine.end(), pid) != mine.end()) continue;
            const std::string dir = "/proc/" + std::string(e->d_name) + "/task";
            if (DIR* t = opendir(dir.c_str())) {
                while (const dirent* te = readdir(t)) {
                    if (std::atol(te->d_name) <= 0) continue;
                    const auto f = stat_fields(dir + "/" + te->d_name + "/stat");
                    const int policy = f.size() > 41 ? std::atoi(f[41].c_str()) : 0;
                    const int prio = f.size() > 40 ? std::atoi(f[40].c_str()) : 0;
                    if ((policy == 1 || policy == 2) && prio < 99) ++n;  // not the kernel's own (migration, watchdog: 99)
                }
                closedir(t);
            }
        }
        closedir(d);
    }
    return n;
}

// One CPU's time from /proc/stat, in clock ticks: busy (user, nice, system, irq, softirq), steal
// (the hypervisor ran something else on it) and all of it (idle and iowait too).
struct CpuTimes {
    double busy = 0, steal = 0, all = 0;
};
inline CpuTimes cpu_times(int cpu) {
    std::istringstream in(slurp("/proc/stat"));
    const std::string want = "cpu" + std::to_string(cpu);
    CpuTimes t;
    for (std::string line; std::getline(in, line);) {
        std::istringstream f(line);
        std::string name;
        f >> name;
        if (name != want) continue;
        double v[8] = {};
        for (double& x : v) f >> x;  // user nice system idle iowait irq softirq steal
        t.busy = v[0] + v[1] + v[2] + v[5] + v[6];
        t.steal = v[7];
        t.all = t.busy + t.steal + v[3] + v[4];
        break;
    }
    return t;
}

// utime + stime, in clock ticks, of the threads of `pid` whose name is one of `names`.
template <class Names>
double threads_cpu_ticks(pid_t pid, const Names& names) {
    const std::string dir = "/proc/" + std::to_string(pid) + "/task";
    double ticks = 0;
    if (DIR* d = opendir(dir.c_str())) {
        while (const dirent* e = readdir(d)) {
            if (std::atol(e->d_name) <= 0) continue;
            std::string comm = slurp(dir + "/" + e->d_name + "/comm");
            if (!comm.empty() && comm.back() == '\n') comm.pop_back();
            if (std::find(std::begin(names), std::end(names), comm) == std::end(names)) continue;
            const auto f = stat_fields(dir + "/" + e->d_name + "/stat");
            if (f.size() > 15) ticks += std::atof(f[14].c_str()) + std::atof(f[15].c_str());
        }
        closedir(d);
    }
    return ticks;
}

// The processes started by any of `roots`, at any depth, and the roots.
inline std::vector<pid_t> process_trees(const std::vector<pid_t>& roots) {
    std::map<pid_t, std::vector<pid_t>> children;
    if (DIR* d = opendir("/proc")) {
        while (const dirent* e = readdir(d)) {
            const long pid = std::atol(e->d_name);
            if (pid <= 0) continue;
            const auto f = stat_fields("/proc/" + std::string(e->d_name) + "/stat");
            if (f.size() > 4) children[static_cast<pid_t>(std::atol(f[4].c_str()))].push_back(static_cast<pid_t>(pid));
        }
        closedir(d);
    }
    std::vector<pid_t> out;
    for (std::vector<pid_t> todo = roots; !todo.empty();) {
        const pid_t p = todo.back();
        todo.pop_back();
        if (p <= 0 || std::find(out.begin(), out.end(), p) != out.end()) continue;
        out.push_back(p);
        for (pid_t c : children[p]) todo.push_back(c);
    }
    return out;
}

// "0: 84 threads in 27 processes": every thread of `pids` by the CPUs it may run on.
inline std::string affinity_census(const std::vector<pid_t>& pids) {
    std::map<std::string, int> threads;
    for (pid_t p : pids) {
        const std::string dir = "/proc/" + std::to_string(p) + "/task";
        if (DIR* t = opendir(dir.c_str())) {
            while (const dirent* te = readdir(t))
                if (std::atol(te->d_name) > 0) ++threads[cpus_allowed(dir + "/" + te->d_name)];
            closedir(t);
        }
    }
    std::string out;
    for (const auto& [cpus, n] : threads) out += (out.empty() ? "" : "; ") + cpus + ": " + std::to_string(n) + " threads";
    return (out.empty() ? std::string("none") : out) + " in " + std::to_string(pids.size()) + " processes";
}

inline std::string load_average() {
    std::string s = slurp("/proc/loadavg");
    return s.substr(0, s.find(' ', s.find(' ', s.find(' ') + 1) + 1));
}

inline double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace bench_station
