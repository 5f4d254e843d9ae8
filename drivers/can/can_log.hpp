// CAN log in candump's -l format, "(sec.usec) can0 ID#DATA", one frame a line: 3 hex digits for
// an 11-bit id, 8 for a 29-bit or error-flagged id, "#R" (then the DLC digit if not 0, as candump
// writes it) for remote frames. The writer formats into
// a preallocated single-producer/single-consumer byte ring (no allocation or syscall in append, so
// the 1 kHz loop may log); flush() writes to the file from outside the loop. parse_line reads the
// same format, including logs from candump on the rig.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "drivers/can/bus.hpp"
#include "drivers/can/frame.hpp"
#include "rt/time.hpp"

namespace teleop::can {

// Formats one line with '\n'; returns its length, or 0 if `cap` is too small (64 is enough).
std::size_t format_line(const Frame& f, rt::Nanos t, const char* ifname, char* out, std::size_t cap) noexcept;

struct LogEntry {
    rt::Nanos t = 0;
    char ifname[17] = {};
    Frame f;
};
enum class ParseStatus : std::uint8_t { kOk, kBlank, kBadTimestamp, kBadInterface, kBadId, kBadData, kCanFd };
const char* to_string(ParseStatus s) noexcept;
ParseStatus parse_line(const char* line, std::size_t len, LogEntry& out) noexcept;

class LogWriter {
public:
    // Start-up: creates `path` or appends to it (never truncates); nullptr with a message in *err on failure.
    static std::unique_ptr<LogWriter> open(const std::string& path, const std::string& ifname,
                                           std::string* err, std::size_t capacity = 1 << 20);
    LogWriter(int fd, const std::string& ifname, std::size_t capacity);
    ~LogWriter();
    LogWriter(const LogWriter&) = delete;
    LogWriter& operator=(const LogWriter&) = delete;

    void append(const Frame& f, rt::Nanos t) noexcept;  // producer
    bool flush() noexcept;                              // consumer; false on a write error
    // The errno of the last failed write (ENOSPC: the disk is full), 0 if none failed; the frames
    // that did not fit the buffer meanwhile are counted in dropped(). Consumer side.
    int write_error() const noexcept { return write_errno_; }
    // Bytes taken but not yet written (after a failed write: what a close now would lose).
    std::size_t pending_bytes() const noexcept { return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_relaxed); }
    // Before the first flush: once the file at `path` (this writer's) holds max_bytes, flush()
    // renames it PATH.1 (replacing an older .1) and starts a new PATH, so a session's log never
    // takes more than about 2 x max_bytes on disk (0: no limit).
    void rotate_at(std::uint64_t max_bytes, const std::string& path) noexcept;
    std::uint64_t rotations() const noexcept { return rotations_; }
    std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
    std::uint64_t lines() const noexcept { return lines_.load(std::memory_order_relaxed); }

private:
    int fd_;
    char ifname_[17] = {};
    std::unique_ptr<char[]> buf_;
    std::size_t cap_;
    std::atomic<std::size_t> head_{0}, tail_{0};  // head: producer writes, tail: consumer
    std::atomic<std::uint64_t> dropped_{0}, lines_{0};
    std::uint64_t max_bytes_ = 0, written_ = 0, rotations_ = 0;  // the consumer's (flush's) own
    int write_errno_ = 0;
    std::string path_;
    void rotate() noexcept;
};

// A Bus that logs every frame it sends and receives, stamped with the inner bus's now().
class LoggedBus final : public Bus {
public:
    LoggedBus(Bus& inner, LogWriter& log) : inner_(inner), log_(log) {}
    TxStatus send(const Frame& f) noexcept override;
    RxStatus receive(Frame& f, rt::Nanos timeout) noexcept override;
    BusState state() const noexcept override { return inner_.state(); }
    rt::Nanos now() const noexcept override { return inner_.now(); }
    const BusCounters& counters() const noexcept override { return inner_.counters(); }

private:
    Bus& inner_;
    LogWriter& log_;
};

}  // namespace teleop::can
