// Command line of teleop-latency: cyclictest's options where they mean the same.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace teleop::tools {

struct LatencyOptions {
    int priority = 80;             // cyclictest's default is SCHED_OTHER; ours is teleopd's device-loop priority
    long interval_us = 1000;
    long distance_us = 500;        // added per further thread, 0 with -h (as cyclictest)
    std::uint64_t loops = 0;       // 0: until -D or a signal
    double duration_s = 0;         // 0: no limit
    int threads = 1;
    bool affinity = false;
    std::vector<int> cpus;         // -a CPUSET; empty with -a: thread N on CPU N
    bool mlockall = false;
    bool quiet = false;
    long histogram_us = 0;         // -h US; 0: no histogram output
    std::string json_file;
    bool enforce = false;          // --enforce: refuse to run without full real-time
    bool help = false;
    std::string cmdline;
};

// "" on success, else a message naming the bad option.
std::string parse_latency_options(int argc, char** argv, LatencyOptions& out);
const char* latency_usage();

}  // namespace teleop::tools
