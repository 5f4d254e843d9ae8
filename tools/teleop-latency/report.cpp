#include "tools/teleop-latency/report.hpp"

#include <cstdio>
#include <ctime>
#include <fstream>
#include <sstream>
#include <sys/utsname.h>

namespace teleop::tools {
namespace {

std::string json_string(const std::string& s) {
    std::string r = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') r += '\\';
        r += c;
    }
    return r + "\"";
}

}  // namespace

std::string policy_header(bool fifo) {
    std::ifstream f("/proc/loadavg");
    std::string load;
    std::getline(f, load);
    return std::string("policy: ") + (fifo ? "fifo" : "other") + ": loadavg: " + load + "          ";
}

std::string time_stamp() {
    char buf[64];
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    localtime_r(&t, &tm);
    std::strftime(buf, sizeof buf, "%a, %d %b %Y %T %z", &tm);
    return buf;
}

std::string write_json(const std::string& path, const LatencyOptions& o, const std::vector<ThreadResult>& threads,
                       const std::string& start_time, const std::string& end_time, bool realtime) {
    // cyclictest 2.4 spells two keys with a colon inside ("cmdline:", "rt_test_version:"); the
    // same spelling keeps readers written for it working.
    utsname u{};
    uname(&u);
    std::ostringstream j;
    j << "{\n  \"file_version\": 1,\n  \"cmdline:\": " << json_string(o.cmdline)
      << ",\n  \"rt_test_version:\": \"teleop-latency 1\",\n  \"start_time\": " << json_string(start_time)
      << ",\n  \"end_time\": " << json_string(end_time) << ",\n  \"return_code\": 0,\n  \"sysinfo\": {\n"
      << "    \"sysname\": " << json_string(u.sysname) << ",\n    \"nodename\": " << json_string(u.nodename)
      << ",\n    \"release\": " << json_string(u.release) << ",\n    \"version\": " << json_string(u.version)
      << ",\n    \"machine\": " << json_string(u.machine) << ",\n    \"realtime\": " << (realtime ? 1 : 0)
      << "\n  },\n  \"num_threads\": " << threads.size() << ",\n  \"resolution_in_ns\": 0,\n  \"thread\": {\n";
    for (std::size_t i = 0; i < threads.size(); ++i) {
        const auto& t = threads[i].latency;
        j << "    \"" << i << "\": {\n      \"histogram\": {";
        bool first = true;
        for (std::size_t b = 0; b < t.bins.size(); ++b) {
            if (!t.bins[b]) continue;
            j << (first ? "" : ",") << "\n        \"" << b << "\": " << t.bins[b];
            first = false;
        }
        char avg[32];
        std::snprintf(avg, sizeof avg, "%.2f", threads[i].avg_us);
        j << (first ? "" : "\n      ") << "},\n      \"cycles\": " << t.cycles << ",\n      \"min\": " << t.min_us
          << ",\n      \"max\": " << t.max_us << ",\n      \"avg\": " << avg << ",\n      \"cpu\": " << threads[i].cpu
          << ",\n      \"node\": 0\n    }" << (i + 1 < threads.size() ? "," : "") << "\n";
    }
    j << "  }\n}\n";
    std::ofstream f(path);
    if (!f) return "cannot write " + path;
    f << j.str();
    return f ? "" : "error writing " + path;
}

}  // namespace teleop::tools
