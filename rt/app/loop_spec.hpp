// How an application hands its loops to a runner: the step, its name, period and real-time
// settings. teleopd gives them to the PeriodicRunner, the system tests to the LockstepRunner.
#pragma once

#include <string>

#include "rt/step.hpp"

namespace teleop::app {

struct LoopSpec {
    rt::Step* step = nullptr;
    std::string name;
    rt::Nanos period = rt::kMillisecond;
    int priority = 0;  // SCHED_FIFO priority, 0 = SCHED_OTHER
    int cpu = -1;
};

}  // namespace teleop::app
