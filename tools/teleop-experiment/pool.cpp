#include "tools/teleop-experiment/pool.hpp"

#include <cstdio>
#include <fstream>
#include <atomic>
#include <new>
#include <sstream>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

namespace teleop::experiment_tool {

std::vector<std::string> run_parallel(int jobs, int workers, const std::function<std::string(int)>& fn,
                                      const std::string& scratch_dir, std::string* error) {
    std::vector<std::string> out(static_cast<std::size_t>(jobs));
    if (jobs <= 0) return out;
    workers = std::max(1, std::min(workers, jobs));
    auto path = [&](int j) { return scratch_dir + "/job-" + std::to_string(j) + ".txt"; };
    // the next job to take, shared by the workers: each takes one when it is free, so a long job
    // does not leave the other core idle at the end (jobs are listed longest first)
    void* shared = mmap(nullptr, sizeof(std::atomic<int>), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (shared == MAP_FAILED) {
        *error = "mmap failed";
        return {};
    }
    auto* next = new (shared) std::atomic<int>(0);
    std::fflush(nullptr);
    std::vector<pid_t> pids;
    for (int w = 0; w < workers; ++w) {
        const pid_t pid = fork();
        if (pid < 0) {
            munmap(shared, sizeof(std::atomic<int>));
            *error = "fork failed";
            return {};
        }
        if (pid == 0) {
            for (int j = next->fetch_add(1); j < jobs; j = next->fetch_add(1)) {
                const std::string text = fn(j);
                std::ofstream f(path(j) + ".part");
                f << text;
                f.close();
                if (!f || std::rename((path(j) + ".part").c_str(), path(j).c_str()) != 0) _exit(3);
            }
            _exit(0);
        }
        pids.push_back(pid);
    }
    bool ok = true;
    for (pid_t p : pids) {
        int st = 0;
        if (waitpid(p, &st, 0) != p || !WIFEXITED(st) || WEXITSTATUS(st) != 0) ok = false;
    }
    munmap(shared, sizeof(std::atomic<int>));
    for (int j = 0; j < jobs && ok; ++j) {
        std::ifstream f(path(j));
        if (!f) {
            ok = false;
            break;
        }
        std::stringstream s;
        s << f.rdbuf();
        out[static_cast<std::size_t>(j)] = s.str();
        std::remove(path(j).c_str());
    }
    if (!ok) {
        *error = "a worker failed (see its message above)";
        return {};
    }
    return out;
}

}  // namespace teleop::experiment_tool
