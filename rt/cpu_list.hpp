// A kernel CPU list as /sys/devices/system/cpu/{online,isolated,nohz_full} and Cpus_allowed_list
// write it ("0-1,3"): the CPUs it names, in order; empty for "" or "(null)". One parser for
// teleopd's pre-flight and the tools that place threads beside the loops.
#pragma once

#include <set>
#include <sstream>
#include <string>

namespace teleop::rt {

inline std::set<int> cpu_list(const std::string& text) {
    std::set<int> out;
    std::istringstream in(text);
    for (std::string part; std::getline(in, part, ',');) {
        int a = 0, b = 0;
        char dash = 0;
        std::istringstream p(part);
        if (!(p >> a)) continue;
        if (p >> dash >> b && dash == '-') for (int c = a; c <= b; ++c) out.insert(c);
        else out.insert(a);
    }
    return out;
}

}  // namespace teleop::rt
