// The sub-commands of teleop-telemetry. Each returns the process exit status:
// 0 done, 1 the segment is missing, unreadable or bad (message on stderr), 2 usage.
#pragma once

#include <cstdint>
#include <string>

namespace teleop::tools {

struct Options {
    std::string segment;
    std::string channel;      // --csv: only this one
    double duration_s = 0;    // 0: until Ctrl-C (or --samples)
    std::uint64_t samples = 0;  // --csv: per channel
    double interval_ms = 500;   // --watch refresh
    bool from_oldest = false;
};

bool stop_requested();  // set by SIGINT/SIGTERM

int cmd_list();
int cmd_remove_stale();
int cmd_watch(const Options& o);
int cmd_csv(const Options& o);
int cmd_demo(const Options& o);

}  // namespace teleop::tools
