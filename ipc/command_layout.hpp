// Byte layout of a command segment, version 1 (docs/commands.md has the same as a table): the
// experimenter's commands to one teleopd box, beside its telemetry segment.
//
//   [0, 128)      CommandHeader      (written once by teleopd; client_pid by the writer holding the lock)
//   [128, 192)    u64 head           records published so far, stored (release) by the writer
//   [192, 256)    u64 tail           records consumed so far, stored (release) by the control loop
//   [256, ..)     CommandRecord[kCommandCapacity], record n in slot n % capacity
//
// Native byte order, no pointers, every shared word accessed through the __atomic builtins of
// telemetry_layout.hpp. One writer process at a time (flock on the segment file) and one reader
// (the box's control loop): an SPSC ring in the shape of ipc/spsc_ring.hpp, in shared memory.
#pragma once

#include <cstddef>
#include <cstdint>

namespace teleop::ipc::command {

// "TELEOPCM" read as a little-endian u64.
inline constexpr std::uint64_t kMagic = 0x4D43504F454C4554ull;
inline constexpr std::uint32_t kVersion = 1;
inline constexpr std::uint32_t kCapacity = 16;  // power of two; a human types far fewer per tick
inline constexpr std::uint32_t kDrainPerTick = 4;  // the loop handles at most this many per tick
inline constexpr std::size_t kObjectNameBytes = 32;

enum class Kind : std::uint32_t { none = 0, precontact = 1, mapping = 2, kp = 3, object = 4, stop = 5, status = 6 };
inline constexpr std::uint32_t kKinds = 7;

// Why a command was refused (0: accepted). Text: reason_text() in command_ring.hpp.
enum class Reason : std::uint8_t {
    accepted = 0,
    malformed = 1,      // the record's check word or sequence number is wrong (torn or garbage)
    unknown_kind = 2,   // a kind this box does not know (a newer client?)
    out_of_range = 3,   // k_p outside the config's [kp_min, kp_max], or a mapping other than 0/1
    wrong_state = 4,    // e.g. k_p under the variable mapping, pre-contact while one runs / link down
    not_this_box = 5,   // a master command sent to the slave or the reverse
    no_world = 6,       // "object" on a box whose devices are real: there is no emulated world
    unknown_object = 7, // the world has no object of that name
};
inline constexpr std::uint8_t kReasons = 8;

// Mapping values of a Kind::mapping record.
inline constexpr double kMappingConstant = 0.0, kMappingVariable = 1.0;

struct CommandHeader {
    std::uint64_t magic;  // written last, with release
    std::uint32_t version;
    std::uint32_t record_bytes;  // sizeof(CommandRecord), a stride check
    std::uint32_t capacity;
    std::int32_t owner_pid;   // teleopd
    std::int32_t client_pid;  // the writer that holds the lock (atomic; 0 before the first one)
    std::uint32_t reserved0;
    std::uint64_t created_unix_ns;
    char name[32];  // the telemetry segment this one belongs to
    std::uint8_t reserved[56];
};

struct CommandRecord {
    std::uint64_t seq;    // = its ring index + 1: the number its acknowledgement carries
    std::uint32_t kind;   // Kind
    std::uint32_t check;  // FNV-1a over the record with this word zero (record_check)
    double value;         // kp: deg/m; mapping: kMappingConstant / kMappingVariable
    char object[kObjectNameBytes];  // object: the object's name, NUL-terminated
    std::uint8_t reserved[8];
};

inline constexpr std::size_t kHeadOffset = 128, kTailOffset = 192, kRecordsOffset = 256;
inline constexpr std::size_t kSegmentBytes = kRecordsOffset + sizeof(CommandRecord) * kCapacity;

static_assert(sizeof(CommandHeader) == 128 && offsetof(CommandHeader, client_pid) == 24);
static_assert(offsetof(CommandHeader, name) == 40);
static_assert(sizeof(CommandRecord) == 64 && offsetof(CommandRecord, value) == 16 && offsetof(CommandRecord, object) == 24);
static_assert((kCapacity & (kCapacity - 1)) == 0);

// The acknowledgement, one telemetry sample on the box's "command" channel per record drained
// (accepted or refused), with the box's command-related state after it.
struct CommandAck {
    std::int64_t t_ns;
    std::uint64_t seq;
    std::uint8_t kind, reason, variable_mapping, precontact;  // precontact: control::PreContactState
    std::uint8_t placed_object, next_object, box, pad0;       // objects: hand_emu::ObjectId; box: 1 master, 2 slave
    double value;                   // the record's value, echoed
    double k_p_deg_per_m;           // master: k_p target after the command
    double kp_min_deg_per_m, kp_max_deg_per_m;  // master: the accepted range
    std::uint64_t accepted, refused, malformed;  // totals since start
};
static_assert(sizeof(CommandAck) == 80);

inline constexpr std::uint8_t kBoxMaster = 1, kBoxSlave = 2;

}  // namespace teleop::ipc::command
