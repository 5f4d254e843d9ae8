// Result output of teleop-latency: the live status and final lines in cyclictest's layout, and
// cyclictest's JSON.
#pragma once

#include <string>
#include <vector>

#include "rt/cyclictest_format.hpp"
#include "tools/teleop-latency/options.hpp"

namespace teleop::tools {

struct ThreadResult {
    rt::ThreadLatency latency;
    double avg_us = 0;  // unrounded, for JSON
    int cpu = -1;
};

std::string policy_header(bool fifo);  // "policy: fifo: loadavg: ..."
// "" on success, else what failed.
std::string write_json(const std::string& path, const LatencyOptions& o, const std::vector<ThreadResult>& threads,
                       const std::string& start_time, const std::string& end_time, bool realtime);
std::string time_stamp();  // RFC 2822, as cyclictest's JSON

}  // namespace teleop::tools
