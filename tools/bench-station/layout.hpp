// Where bench-station puts teleopd's loops, the station and its clients on this host's CPUs.
// deployed: the rig's layout (tools/deploy/master.toml, teleopd-master.service) scaled to the host.
// On the rig the real-time loops pin themselves to isolated CPUs (rt.<loop>.cpu = 2, 3) and
// everything else, teleopd's process (so its chores and supervisor loops, which have no CPU of
// their own), the station (`--cpu`) and the browsers, runs on the housekeeping CPUs (the unit's
// CPUAffinity=0 1). Here: the loops of both boxes on the highest isolated CPU if the kernel
// isolates any (on the rig, whose default affinity leaves them out), else on the highest CPU
// bench-station may use; the rest on the others. bench-station sets its own affinity to the housekeeping CPUs before it
// starts anything, so teleopd, the station, Chromium and its children and the WebSocket reader
// thread all inherit it; teleopd's runner then moves only the pinned loops (pthread affinity).
// shared: no pinning at all, everything on every CPU (bench-station before the layouts).
#pragma once

#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

#include "rt/cpu_list.hpp"

namespace bench_station {

struct Layout {
    bool deployed = false;
    int rt_cpu = -1;                // deployed: the CPU of every pinned loop
    std::vector<int> housekeeping;  // deployed: every other CPU bench-station may use

    static std::vector<int> allowed_cpus() {
        std::vector<int> out;
        cpu_set_t set;
        CPU_ZERO(&set);
        if (sched_getaffinity(0, sizeof set, &set) != 0) return out;
        for (int c = 0; c < CPU_SETSIZE; ++c)
            if (CPU_ISSET(c, &set)) out.push_back(c);
        return out;
    }
    // The kernel's isolated CPUs (isolcpus=), from a list like "2-3" or "2,3"; those that exist.
    static std::vector<int> isolated_cpus(const std::string& path = "/sys/devices/system/cpu/isolated") {
        std::ifstream in(path);
        std::string list;
        std::getline(in, list);
        std::vector<int> out;
        const long n = sysconf(_SC_NPROCESSORS_CONF);
        for (int c : teleop::rt::cpu_list(list))
            if (c >= 0 && c < n && c < CPU_SETSIZE) out.push_back(c);
        return out;
    }
    // deployed if asked (or by default) and there are two CPUs to split; "" or why not. The
    // loops' CPU: the highest isolated one, else the highest allowed one; housekeeping: the
    // allowed ones but that.
    static Layout choose(const std::string& asked, std::string* why, const std::vector<int>& isolated = isolated_cpus()) {
        Layout l;
        const std::vector<int> cpus = allowed_cpus();
        const int rt = !isolated.empty() ? isolated.back() : cpus.empty() ? -1 : cpus.back();
        std::vector<int> rest;
        for (int c : cpus)
            if (c != rt && std::find(isolated.begin(), isolated.end(), c) == isolated.end()) rest.push_back(c);
        if (asked == "shared" || (asked.empty() && (rt < 0 || rest.empty()))) return l;
        if (rt < 0 || rest.empty())
            return *why = "--layout deployed needs two CPUs, this process may use " + std::to_string(cpus.size()), l;
        l.deployed = true;
        l.rt_cpu = rt;
        l.housekeeping = rest;
        return l;
    }
    // deployed: this process (and so every child it starts from now on) to the housekeeping CPUs.
    std::string apply() const {
        if (!deployed) return "";
        cpu_set_t set;
        CPU_ZERO(&set);
        for (int c : housekeeping) CPU_SET(static_cast<std::size_t>(c), &set);
        return sched_setaffinity(0, sizeof set, &set) == 0 ? "" : "sched_setaffinity to the housekeeping CPUs failed";
    }
    std::string housekeeping_list() const {
        std::string s;
        for (int c : housekeeping) s += (s.empty() ? "" : ",") + std::to_string(c);
        return s;
    }
    // The cpu of a pinned loop in the [rt] table bench-station writes.
    int loop_cpu() const { return deployed ? rt_cpu : -1; }
    std::string describe() const {
        if (!deployed) return "shared (no pinning: the loops, the station and its clients on every CPU)";
        return "deployed (io, link, estimator of both boxes on CPU " + std::to_string(rt_cpu) + "; teleopd's process, its chores and supervisor loops, "
               "the station (--cpu " + std::to_string(housekeeping.front()) + ") and the clients on CPU " + housekeeping_list() + ")";
    }
};

}  // namespace bench_station
