// Writer side of a telemetry segment: POSIX shared memory /dev/shm/teleop-<name>, mode 0640.
//
//   auto seg = Segment::create("slave", schema);      // start-up: allocates, maps, prefaults
//   if (!seg) { report(seg.error()); ... }
//   auto hand = seg.value()->writer("hand");          // one ChannelWriter per channel, once
//   ...
//   hand.value().write(&sample);                      // hot path: wait-free, no syscall, no allocation
//
// Exactly one thread writes a channel. Readers map the segment read-only and keep all their
// state in their own memory, so a slow, stopped or crashed reader cannot delay or corrupt the
// writer (there is no reader registration, lock or shared reader counter at all).
//
// Lifetime: the Segment's destructor marks the segment closed and removes the file (only if the
// path still names our file). A writer that crashes leaves the file behind: readers then report
// "writer pid N is not running" (SegmentReader::writer_state() == dead), `teleop-telemetry --list`
// shows it as stale, and the next Segment::create() of the same name replaces it.
//
// Truncation: another process can shrink the file under the writer (`truncate -s 0`), and the next
// store into the mapping would then kill the writer with SIGBUS, skipping its safe shutdown. After
// install_truncation_guard(), a SIGBUS inside a live segment's mapping maps anonymous memory over
// that mapping (the faulting store then completes, harmlessly, into private memory) and marks the
// segment truncated(); the writer's owner polls that and stops safely. Any other SIGBUS goes to
// the handler that was installed before (or the default: the process dies as it would have).
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "ipc/result.hpp"
#include "ipc/telemetry_layout.hpp"
#include "ipc/telemetry_schema.hpp"

namespace teleop::ipc {

// "/dev/shm/teleop-<name>" and the shm_open name "/teleop-<name>".
std::string segment_path(std::string_view name);
std::string segment_shm_name(std::string_view name);

class ChannelWriter {
public:
    ChannelWriter() = default;
    ChannelWriter(const ChannelWriter&) = delete;
    ChannelWriter& operator=(const ChannelWriter&) = delete;
    ChannelWriter(ChannelWriter&& other) noexcept { *this = std::move(other); }
    ChannelWriter& operator=(ChannelWriter&& other) noexcept;

    // Publishes one sample: reads exactly sample_bytes() bytes from `sample`. Overwrites the oldest slot when the ring is
    // full (readers that fell behind count it as lost). Wait-free: a fixed number of stores.
    void write(const void* sample) noexcept;

    // Typed helper: false (and counted) when sizeof(T) is not the channel's sample size.
    template <class T>
    bool write_as(const T& sample) noexcept {
        static_assert(std::is_trivially_copyable_v<T>, "telemetry samples are trivially copyable");
        if (sizeof(T) != sample_bytes_ || control_ == nullptr) {
            ++size_mismatches_;
            return false;
        }
        write(&sample);
        return true;
    }

    bool bound() const noexcept { return control_ != nullptr; }
    std::uint64_t written() const noexcept { return next_; }
    std::uint32_t sample_bytes() const noexcept { return sample_bytes_; }
    std::uint64_t size_mismatches() const noexcept { return size_mismatches_; }

private:
    friend class Segment;
    layout::RingControl* control_ = nullptr;
    std::byte* slots_ = nullptr;
    std::uint64_t mask_ = 0;
    std::uint32_t stride_ = 0;
    std::uint32_t sample_bytes_ = 0;
    std::uint64_t next_ = 0;  // our own copy of `written`: the hot path never reads shared memory
    std::uint64_t size_mismatches_ = 0;
};

class Segment {
public:
    // Validates the schema, creates and sizes the file, maps and prefaults it, writes the header.
    // Fails with a specific message (bad name or schema, a live writer already owns the name,
    // permission, no space in /dev/shm, ...).
    static Result<std::unique_ptr<Segment>> create(std::string_view name, const Schema& schema);

    Segment(const Segment&) = delete;
    Segment& operator=(const Segment&) = delete;
    ~Segment();

    // The writer of one channel; a second request for the same channel fails (one writer each).
    Result<ChannelWriter> writer(std::string_view channel);

    const std::string& name() const noexcept { return name_; }
    const std::string& path() const noexcept { return path_; }
    std::size_t bytes() const noexcept { return bytes_; }
    const Schema& schema() const noexcept { return schema_; }
    // The file was truncated under us: samples since go nowhere (see the header comment).
    bool truncated() const noexcept;

    // Process-wide, start-up only (sigaction); idempotent. Protects every segment created.
    static void install_truncation_guard();

private:
    Segment() = default;
    std::string name_, path_;
    Schema schema_;
    std::byte* base_ = nullptr;
    std::size_t bytes_ = 0;
    dev_t dev_ = 0;
    ino_t ino_ = 0;
    std::vector<bool> taken_;
    int guard_slot_ = -1;  // in the SIGBUS guard's table, -1 if it was full
};

}  // namespace teleop::ipc
