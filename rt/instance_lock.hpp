// One teleopd per device: before a box touches its hand, its Falcon, its CAN log or its telemetry
// name, it takes an exclusive flock(2) on one lock file per resource, with its pid written inside.
// A second instance given the same resources (another port, same devices) fails there, naming the
// holder's pid, instead of truncating the first one's log or homing a hand already under control.
// The kernel drops a flock when its holder dies, so a crash leaves no stale lock behind (only the
// file, which the next holder reuses).
#pragma once

#include <memory>
#include <string>
#include <sys/types.h>
#include <vector>

namespace teleop::rt {

struct LockClaim {
    std::string key;   // the lock file's stem: "can-can0", "telemetry-slave"; any characters
    std::string what;  // what the resource is, for the message: "CAN interface can0"
};

class InstanceLock {
public:
    // $TELEOP_LOCK_DIR if set; else /run/teleop when it exists or can be made (root); else
    // $XDG_RUNTIME_DIR/teleop; else /tmp/teleop-locks-<uid>.
    static std::string default_dir();

    // All the claims or none. On failure *error says which resource, which pid holds it, and the
    // lock file; *holder is that pid (0 when the lock is held but names none, -1 on other errors).
    static std::unique_ptr<InstanceLock> acquire(const std::string& dir, const std::vector<LockClaim>& claims,
                                                 std::string* error, pid_t* holder);

    InstanceLock(const InstanceLock&) = delete;
    InstanceLock& operator=(const InstanceLock&) = delete;
    ~InstanceLock();  // releases every lock (the files stay)

    // The lock file a claim uses under `dir` (its key with unsafe characters replaced).
    static std::string path_for(const std::string& dir, const std::string& key);

private:
    InstanceLock() = default;
    std::vector<int> fds_;
};

}  // namespace teleop::rt
