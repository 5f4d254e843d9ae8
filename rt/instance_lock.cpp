#include "rt/instance_lock.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <functional>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

namespace teleop::rt {
namespace {

bool usable_dir(const std::string& dir) {
    if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) return false;
    struct stat st{};
    return ::stat(dir.c_str(), &st) == 0 && S_ISDIR(st.st_mode) && ::access(dir.c_str(), W_OK | X_OK) == 0;
}

// The pid a holder wrote into its lock file; 0 if it wrote none (yet).
pid_t read_holder(int fd) {
    char buf[32] = {};
    const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
    if (n <= 0) return 0;
    const long pid = std::strtol(buf, nullptr, 10);
    return pid > 0 ? static_cast<pid_t>(pid) : 0;
}

}  // namespace

std::string InstanceLock::default_dir() {
    if (const char* d = std::getenv("TELEOP_LOCK_DIR"); d != nullptr && *d != '\0') return d;
    if (usable_dir("/run/teleop")) return "/run/teleop";
    if (const char* x = std::getenv("XDG_RUNTIME_DIR"); x != nullptr && *x != '\0') {
        const std::string d = std::string(x) + "/teleop";
        if (usable_dir(d)) return d;
    }
    return "/tmp/teleop-locks-" + std::to_string(::geteuid());
}

std::string InstanceLock::path_for(const std::string& dir, const std::string& key) {
    std::string stem;
    for (char c : key) {
        const bool safe = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' ||
                          c == '_' || c == '-';
        stem += safe ? c : '_';
    }
    if (stem.size() > 120) {  // a long CAN log path: keep its tail, tell apart by a hash of all of it
        char h[20];
        std::snprintf(h, sizeof h, "%016zx", std::hash<std::string>{}(key));
        stem = stem.substr(0, 40) + "-" + h + "-" + stem.substr(stem.size() - 60);
    }
    return dir + "/" + stem + ".lock";
}

std::unique_ptr<InstanceLock> InstanceLock::acquire(const std::string& dir, const std::vector<LockClaim>& claims,
                                                    std::string* error, pid_t* holder) {
    *holder = -1;
    if (!usable_dir(dir)) {
        *error = "lock directory " + dir + ": " + std::strerror(errno) +
                 "; make it writable or set TELEOP_LOCK_DIR to a directory that is";
        return nullptr;
    }
    std::unique_ptr<InstanceLock> lock(new InstanceLock());
    for (const LockClaim& c : claims) {
        const std::string path = path_for(dir, c.key);
        const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK, 0644);
        if (fd < 0) {
            *error = c.what + ": cannot open lock file " + path + ": " + std::strerror(errno);
            return nullptr;  // the destructor releases the claims already taken
        }
        struct stat st{};
        if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
            ::close(fd);
            *error = c.what + ": lock file " + path + " is not a regular file; remove it";
            return nullptr;
        }
        if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
            const int e = errno;
            *holder = e == EWOULDBLOCK ? read_holder(fd) : -1;
            ::close(fd);
            if (e != EWOULDBLOCK) {
                *error = c.what + ": cannot lock " + path + ": " + std::strerror(e);
            } else {
                *error = c.what + " is in use by " +
                         (*holder > 0 ? "pid " + std::to_string(*holder) : std::string("another process")) +
                         " (lock " + path + "): stop that instance first, or give this one its own devices and names";
            }
            return nullptr;
        }
        lock->fds_.push_back(fd);
        const std::string pid = std::to_string(::getpid()) + "\n";
        if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
            *error = c.what + ": cannot write the pid into " + path + ": " + std::strerror(errno);
            return nullptr;
        }
    }
    return lock;
}

InstanceLock::~InstanceLock() {
    for (int fd : fds_) ::close(fd);
}

}  // namespace teleop::rt
