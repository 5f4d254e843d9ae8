// Reader side of a telemetry segment. Decodes the layout from the segment's own header (no
// compile-time knowledge of the writer's structs), maps the file read-only, and reads samples
// through per-channel cursors that never block or disturb the writer.
//
//   auto r = SegmentReader::open("slave");            // clear error if missing, bad or truncated
//   auto c = r.value().cursor("hand");                // starts at the newest sample
//   std::vector<std::byte> buf(c.value().spec().effective_sample_bytes());
//   while (c.value().next(buf.data()) == ChannelCursor::Poll::sample) { ... }
//   c.value().lost();                                 // samples overwritten before we read them
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "ipc/result.hpp"
#include "ipc/telemetry_schema.hpp"

namespace teleop::ipc {

struct SegmentInfo {
    std::string name;
    std::string path;
    std::uint32_t version = 0;
    std::uint64_t total_bytes = 0;
    std::int32_t writer_pid = 0;
    std::uint64_t created_unix_ns = 0;
    std::vector<ChannelSpec> channels;  // names, rates, capacities, sample sizes, fields
};

enum class WriterState {
    live,      // writer process running, segment open
    closed,    // writer exited cleanly (the file is normally gone by then)
    dead,      // segment still marked open but its writer pid is not running: it crashed
    replaced,  // the path now names a newer segment: reopen to follow it
};
const char* writer_state_name(WriterState s) noexcept;

class ChannelCursor {
public:
    enum class Poll { sample, empty };
    enum class Start { latest, oldest };

    // Copies the next unread sample (spec().effective_sample_bytes() bytes) into out. Samples the
    // writer overwrote before we got to them are skipped and counted in lost(). Never blocks.
    Poll next(void* out) noexcept;

    std::uint64_t lost() const noexcept { return lost_; }
    std::uint64_t delivered() const noexcept { return delivered_; }
    std::uint64_t position() const noexcept { return next_; }  // number of the next sample wanted
    std::uint64_t written() const noexcept;                     // the writer's count, now
    const ChannelSpec& spec() const noexcept { return *spec_; }

private:
    friend class SegmentReader;
    const ChannelSpec* spec_ = nullptr;
    const std::uint64_t* written_ = nullptr;
    const std::byte* slots_ = nullptr;
    std::uint64_t capacity_ = 0;
    std::uint32_t stride_ = 0;
    std::uint32_t words_ = 0;
    std::uint32_t sample_bytes_ = 0;
    std::uint64_t next_ = 0;
    std::uint64_t lost_ = 0;
    std::uint64_t delivered_ = 0;
};

class SegmentReader {
public:
    // Opens /dev/shm/teleop-<name>. Errors say what is wrong: missing, permission, truncated,
    // wrong magic, other layout version, inconsistent header (naming the channel or field).
    static Result<SegmentReader> open(std::string_view name);

    SegmentReader(SegmentReader&& other) noexcept;
    SegmentReader& operator=(SegmentReader&& other) noexcept;
    SegmentReader(const SegmentReader&) = delete;
    SegmentReader& operator=(const SegmentReader&) = delete;
    ~SegmentReader();

    const SegmentInfo& info() const noexcept { return info_; }
    WriterState writer_state() const;

    // Cursors point into this reader's mapping: they must not outlive it (or a move of it).
    Result<ChannelCursor> cursor(std::string_view channel, ChannelCursor::Start from = ChannelCursor::Start::latest) const;
    ChannelCursor cursor(std::size_t index, ChannelCursor::Start from = ChannelCursor::Start::latest) const;

private:
    SegmentReader() = default;
    SegmentInfo info_;
    std::vector<std::uint64_t> ring_offsets_;
    const std::byte* base_ = nullptr;
    std::size_t bytes_ = 0;
    dev_t dev_ = 0;
    ino_t ino_ = 0;
};

// Checks a segment image of file_bytes bytes (already mapped) and decodes its layout; the error
// text (empty on success) is what SegmentReader::open reports after the path.
std::string decode_segment(const std::byte* base, std::uint64_t file_bytes, SegmentInfo& out,
                           std::vector<std::uint64_t>& ring_offsets);

// Value of a field in a sample, as double (exact for integers below 2^53).
double field_value(const FieldSpec& f, const void* sample) noexcept;
// Formats a field exactly (integers in full, floats with round-trip precision); returns length.
int format_field(const FieldSpec& f, const void* sample, char* buf, std::size_t size) noexcept;

struct SegmentListing {
    std::string name;
    std::string path;
    std::uint64_t file_bytes = 0;
    std::string error;  // empty when the segment decodes
    SegmentInfo info;
    WriterState state = WriterState::dead;
};
// Every /dev/shm/teleop-* entry, sorted by name, each decoded or with the reason it cannot be.
std::vector<SegmentListing> list_segments();

}  // namespace teleop::ipc
