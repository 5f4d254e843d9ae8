// The experimenter's command channel of one teleopd box: POSIX shared memory
// /dev/shm/teleopcmd-<name> (mode 0660), beside the box's telemetry segment /dev/shm/teleop-<name>.
//
//   teleopd (owner, start-up):   auto ring = CommandRing::create("master");
//   control loop (every tick):   CommandRecord r; while (n++ < 4 && ring->poll(r) != Poll::empty) ...
//   teleop-ctl (one at a time):  auto w = CommandWriter::open("master");  // flock, or who holds it
//                                auto seq = w.value().submit(Kind::kp, 440.0);
//
// The consumer side never blocks, allocates or makes a system call; the writer side is a tool's
// and may do all three. The acknowledgement of record `seq` comes back in the box's telemetry
// ("command" channel, CommandAck), not through this segment.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "ipc/command_layout.hpp"
#include "ipc/result.hpp"

namespace teleop::ipc {

// "/dev/shm/teleopcmd-<name>" and the shm_open name "/teleopcmd-<name>" (not "teleop-": the
// telemetry tools list and clean every teleop-* entry as a telemetry segment).
std::string command_segment_path(std::string_view name);
std::string command_shm_name(std::string_view name);

// Who may send commands (docs/security.md): teleopd's user and its group (`teleop` on the rig,
// the unit's Group=) read and write; nobody else may even open the segment.
inline constexpr mode_t kCommandSegmentMode = 0660;

const char* kind_name(command::Kind k) noexcept;      // "precontact", ...; "?" for others
const char* reason_text(command::Reason r) noexcept;  // "accepted", "refused: not this box", ...
// FNV-1a over the record's 64 bytes with its check word taken as zero.
std::uint32_t record_check(const command::CommandRecord& r) noexcept;

class CommandRing {
public:
    // Creates the segment (O_EXCL; a stale one whose teleopd died is replaced), prefaulted.
    static Result<std::unique_ptr<CommandRing>> create(std::string_view name);
    CommandRing(const CommandRing&) = delete;
    CommandRing& operator=(const CommandRing&) = delete;
    ~CommandRing();  // removes the file if the path still names ours

    enum class Poll { empty, record, malformed };
    // Takes the oldest record, if any. record: `out` is valid (its check word covers exactly these
    // bytes, its object name is terminated). malformed: the record (or the writer's head) was
    // garbage; out.seq is the number its writer waits for, the rest zero.
    // Wait-free, no system call.
    Poll poll(command::CommandRecord& out) noexcept;

    std::uint64_t malformed() const noexcept { return malformed_; }
    const std::string& path() const noexcept { return path_; }

private:
    CommandRing() = default;
    std::string name_, path_;
    std::byte* base_ = nullptr;
    dev_t dev_ = 0;
    ino_t ino_ = 0;
    std::uint64_t tail_ = 0;  // our own copy: only this side stores the shared tail
    std::uint64_t malformed_ = 0;
};

class CommandWriter {
public:
    enum class OpenError { none, missing, stale, busy, layout, system };
    // Maps the segment read-write and takes its lock. Fails naming the reason: no such segment
    // (no teleopd running under that name), its teleopd is not running, another version or
    // layout, permission, or another writer holds it (with that writer's pid).
    // *why (optional) classifies the failure for a tool's exit code.
    static Result<CommandWriter> open(std::string_view name, OpenError* why = nullptr);
    CommandWriter(CommandWriter&& other) noexcept { *this = std::move(other); }
    CommandWriter& operator=(CommandWriter&& other) noexcept;
    CommandWriter(const CommandWriter&) = delete;
    CommandWriter& operator=(const CommandWriter&) = delete;
    ~CommandWriter();  // releases the lock

    // Publishes one record; its sequence number, or why not (the ring is full: the box's loop is
    // not draining). `object` is cut to 31 bytes.
    Result<std::uint64_t> submit(command::Kind kind, double value = 0.0, std::string_view object = {});
    std::uint32_t pending() const noexcept;  // records published and not yet taken by the loop

    pid_t owner_pid() const noexcept { return owner_pid_; }
    const std::string& path() const noexcept { return path_; }

private:
    CommandWriter() = default;
    void release() noexcept;
    std::string path_;
    std::byte* base_ = nullptr;
    int fd_ = -1;
    pid_t owner_pid_ = 0;
};

}  // namespace teleop::ipc
