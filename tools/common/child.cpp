#include "tools/common/child.hpp"

#include <cerrno>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "ipc/telemetry_writer.hpp"

extern char** environ;

namespace teleop::tools {
namespace {

double now_s() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void nap() {
    const timespec ts{0, 20'000'000};
    nanosleep(&ts, nullptr);
}

bool reap(Child& c, int flags) {
    int st = 0;
    const pid_t r = waitpid(c.pid, &st, flags);
    if (r != c.pid) return false;
    c.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    c.pid = -1;
    return true;
}

}  // namespace

Child spawn(const std::string& name, const std::vector<std::string>& argv, const std::string& log, std::string* error) {
    Child c;
    c.name = name;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const int rc = posix_spawn(&c.pid, args[0], &fa, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
        *error = "cannot start " + argv[0] + ": " + std::strerror(rc);
        c.pid = -1;
    }
    return c;
}

bool wait_for(Child& c, double timeout_s) {
    if (c.pid < 0) return true;
    // Looks at least once, so a zero timeout asks "has it exited yet?".
    const double end = now_s() + timeout_s;
    for (;;) {
        if (reap(c, WNOHANG)) return true;
        if (now_s() >= end) return false;
        nap();
    }
}

void signal(Child& c, int sig) {
    if (c.pid > 0) kill(c.pid, sig);
}

bool wait_for_segment(const std::string& segment, double timeout_s, const Child& owner) {
    const std::string path = ipc::segment_path(segment);
    const double end = now_s() + timeout_s;
    while (now_s() < end) {
        struct stat st{};
        if (stat(path.c_str(), &st) == 0) return true;
        if (owner.pid > 0 && waitpid(owner.pid, nullptr, WNOHANG) == owner.pid) return false;
        nap();
    }
    return false;
}

}  // namespace teleop::tools
