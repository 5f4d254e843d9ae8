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

#include "ipc/telemetry_record.hpp"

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
    malformed = 1,      // the record's check word or sequence number is wrong, or its object name unterminated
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
// (accepted or refused), with the box's command-related state after it. Declared once (format:
// ipc/telemetry_record.hpp); filled by acknowledge() (command_drain.cpp) from `now`, the `record`,
// the handler's verdict `why` and `state` (CommandState), and the drain's `totals`.
#define TELEOP_COMMAND_ACK(F, A, P)                                                                               \
    F(std::int64_t, t_ns, now, "ns", "the tick's time")                                                           \
    F(std::uint64_t, seq, record.seq, "", "the record's number (1, 2, ... per teleopd run)")                       \
    F(std::uint8_t, kind, record.kind < kKinds ? record.kind : 0, "", "the command (`ipc::command::Kind`: 1 precontact, 2 mapping, 3 kp, 4 object, 5 stop, 6 status; 0 one this box does not know)") \
    F(std::uint8_t, reason, why, "", "0 accepted, else why refused (the reasons below)")                          \
    F(std::uint8_t, variable_mapping, state.variable_mapping, "", "master: 1 under the variable mapping, 0 the constant one, once the command is applied") \
    F(std::uint8_t, precontact, state.precontact, "", "master: the pre-contact machine's state (`control::PreContactState`; a pre-contact starts on the tick after its ack, so that ack still shows the state before it)") \
    F(std::uint8_t, placed_object, state.placed_object, "", "slave with the emulated hand: the object in the hand (`hand_emu::ObjectId`, 0 none)") \
    F(std::uint8_t, next_object, state.next_object, "", "slave with the emulated hand: the object chosen for the next placement (0 the trial list's)") \
    F(std::uint8_t, box, state.box, "", "1 master, 2 slave")                                                      \
    P(pad0, 1)                                                                                                    \
    F(double, value, record.value, "", "the record's value, echoed (kp: deg/m; mapping: 0 constant, 1 variable)") \
    F(double, k_p_deg_per_m, state.k_p_deg_per_m, "deg/m", "master: the k_p ramp's target once the command is applied") \
    F(double, kp_min_deg_per_m, state.kp_min_deg_per_m, "deg/m", "master: the accepted k_p range, low end")       \
    F(double, kp_max_deg_per_m, state.kp_max_deg_per_m, "deg/m", "master: the accepted k_p range, high end")      \
    F(std::uint64_t, accepted, totals.accepted, "", "commands accepted since the box started")                    \
    F(std::uint64_t, refused, totals.refused, "", "commands refused since the box started")                       \
    F(std::uint64_t, malformed, totals.malformed, "", "malformed records since the box started (also counted refused)")

struct CommandAck { TELEOP_TM_STRUCT(TELEOP_COMMAND_ACK) };
static_assert(sizeof(CommandAck) == 80 && offsetof(CommandAck, box) == 22 && offsetof(CommandAck, value) == 24);

inline constexpr std::uint8_t kBoxMaster = 1, kBoxSlave = 2;

}  // namespace teleop::ipc::command
