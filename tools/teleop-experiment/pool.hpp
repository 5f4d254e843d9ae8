// Jobs over the machine's cores: forked workers (one rig each at a time: the rigs share nothing),
// each job's text written to a scratch file and read back in job order, so the output does not
// depend on the number of workers.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace teleop::experiment_tool {

// Runs fn(0..jobs-1) on `workers` processes; returns their outputs in job order, or an empty
// vector with *error set when a worker failed.
std::vector<std::string> run_parallel(int jobs, int workers, const std::function<std::string(int)>& fn,
                                      const std::string& scratch_dir, std::string* error);

}  // namespace teleop::experiment_tool
