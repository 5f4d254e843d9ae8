// Child processes for the tools and the system tests: spawn with stdout and stderr to a file, signal, wait with a timeout.
#pragma once

#include <string>
#include <sys/types.h>
#include <vector>

namespace teleop::tools {

struct Child {
    pid_t pid = -1;
    std::string name;
    int status = -1;  // exit code once reaped; 128 + signal if killed by one
};

// Starts argv[0] with its output in `log`; pid -1 and *error on failure.
Child spawn(const std::string& name, const std::vector<std::string>& argv, const std::string& log, std::string* error);
// Waits up to timeout_s (0: only looks); false if it is still running then.
bool wait_for(Child& c, double timeout_s);
void signal(Child& c, int sig);
// Polls until the telemetry segment exists (teleopd has created its telemetry); false on timeout.
bool wait_for_segment(const std::string& segment, double timeout_s, const Child& owner);

}  // namespace teleop::tools
