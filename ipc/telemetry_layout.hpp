// Byte layout of a telemetry segment, version 1 (docs/ipc.md has the same as a table).
// Native byte order (the magic reads wrong on a machine of the other order), offsets from the
// start of the segment, everything naturally aligned, no pointers (every process maps the segment
// at its own address).
//
//   [0, 128)                     SegmentHeader
//   [128, 128 + 128*C)           ChannelDesc[C]
//   [.., .. + 64*F)              FieldDesc[F]   (all channels' fields, channel by channel)
//   padding to 64
//   per channel, 64-aligned:     RingControl (64 bytes) then capacity * slot_stride bytes of slots
//   slot:                        u64 seq, then the sample rounded up to 8 bytes
//
// Shared words (magic, state, RingControl::written, slot seq, sample words) are only ever accessed
// through the __atomic builtins below, so writer and reader never race in the C++ sense and TSan
// sees every access.
#pragma once

#include <cstddef>
#include <cstdint>

namespace teleop::ipc::layout {

// "TELEOPTM" read as a little-endian u64.
inline constexpr std::uint64_t kMagic = 0x4D54504F454C4554ull;
inline constexpr std::uint32_t kVersion = 1;
inline constexpr std::size_t kLine = 64;

enum class State : std::uint32_t { initialising = 0, live = 1, closed = 2 };

struct SegmentHeader {
    std::uint64_t magic;  // written last, with release: a reader that sees it sees the rest
    std::uint32_t version;
    std::uint32_t header_bytes;  // header + descriptor tables, rounded to 64: first ring starts here
    std::uint64_t total_bytes;   // file size
    std::uint32_t channel_count;
    std::uint32_t field_count;
    std::uint32_t channel_desc_offset;
    std::uint32_t channel_desc_bytes;  // sizeof(ChannelDesc), a stride check for readers
    std::uint32_t field_desc_offset;
    std::uint32_t field_desc_bytes;  // sizeof(FieldDesc)
    std::int32_t writer_pid;
    std::uint32_t state;  // State, atomic
    std::uint64_t created_unix_ns;
    char name[32];
    std::uint8_t reserved[32];
};

struct ChannelDesc {
    char name[32];
    std::uint32_t sample_bytes;
    std::uint32_t slot_stride;  // 8 + sample_bytes rounded up to 8
    std::uint32_t capacity;     // power of two
    std::uint32_t first_field;  // index into the FieldDesc table
    std::uint32_t field_count;
    std::uint32_t reserved0;
    double rate_hz;
    std::uint64_t ring_offset;  // RingControl of this channel
    std::uint64_t ring_bytes;   // 64 + capacity * slot_stride
    std::uint8_t reserved[48];
};

struct FieldDesc {
    char name[32];
    char unit[16];
    std::uint32_t offset;  // inside the sample
    std::uint8_t type;     // FieldType
    std::uint8_t reserved0[3];
    std::uint8_t reserved[8];
};

struct RingControl {
    std::uint64_t written;  // samples completely written so far (atomic, release by the writer)
    std::uint8_t reserved[56];
};

static_assert(sizeof(SegmentHeader) == 128);
static_assert(offsetof(SegmentHeader, version) == 8 && offsetof(SegmentHeader, total_bytes) == 16);
static_assert(offsetof(SegmentHeader, writer_pid) == 48 && offsetof(SegmentHeader, state) == 52);
static_assert(offsetof(SegmentHeader, name) == 64);
static_assert(sizeof(ChannelDesc) == 128);
static_assert(offsetof(ChannelDesc, rate_hz) == 56 && offsetof(ChannelDesc, ring_offset) == 64);
static_assert(sizeof(FieldDesc) == 64);
static_assert(offsetof(FieldDesc, offset) == 48 && offsetof(FieldDesc, type) == 52);
static_assert(sizeof(RingControl) == kLine);

constexpr std::uint64_t round_up(std::uint64_t v, std::uint64_t to) { return (v + to - 1) / to * to; }
constexpr std::uint32_t slot_stride(std::uint32_t sample_bytes) {
    return static_cast<std::uint32_t>(8 + round_up(sample_bytes, 8));
}

// Shared-word access. Loads take const pointers so a reader can use them on its read-only map.
inline std::uint64_t load_acquire(const std::uint64_t* p) noexcept { return __atomic_load_n(p, __ATOMIC_ACQUIRE); }
inline std::uint64_t load_relaxed(const std::uint64_t* p) noexcept { return __atomic_load_n(p, __ATOMIC_RELAXED); }
inline std::uint32_t load_acquire(const std::uint32_t* p) noexcept { return __atomic_load_n(p, __ATOMIC_ACQUIRE); }
inline void store_release(std::uint64_t* p, std::uint64_t v) noexcept { __atomic_store_n(p, v, __ATOMIC_RELEASE); }
inline void store_relaxed(std::uint64_t* p, std::uint64_t v) noexcept { __atomic_store_n(p, v, __ATOMIC_RELAXED); }
inline void store_release(std::uint32_t* p, std::uint32_t v) noexcept { __atomic_store_n(p, v, __ATOMIC_RELEASE); }

// Per-slot sequence numbers (the seqlock): sample n lives in slot n % capacity; while the writer
// copies it the slot's seq is 2n+1 (odd), once complete 2n+2. 0 = never written.
constexpr std::uint64_t seq_writing(std::uint64_t n) { return 2 * n + 1; }
constexpr std::uint64_t seq_done(std::uint64_t n) { return 2 * n + 2; }

}  // namespace teleop::ipc::layout
