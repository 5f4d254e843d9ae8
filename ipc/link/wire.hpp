// The link's wire format, version 3: one fixed-size 200-byte datagram for every packet kind, so a
// packet's length says nothing about its content and a short or long datagram is malformed at once.
// Every field is encoded explicitly little-endian, byte by byte (never a memcpy of a struct, whose
// padding and byte order are the compiler's). docs/protocol.md is the byte-by-byte reference.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "control/hand_shape.hpp"
#include "rt/time.hpp"

namespace teleop::link {

inline constexpr std::uint16_t kMagic = 0x4C54;  // bytes 'T' 'L'
// 2: the report carries K_s's relative std, not a confidence; 3: both carry the haptic lineage
// (Lineage), the payload grew from 80 to 112 bytes for it
inline constexpr std::uint8_t kVersion = 3;
inline constexpr std::size_t kHeaderSize = 56;
inline constexpr std::size_t kPayloadSize = 112;
inline constexpr std::size_t kTagSize = 32;  // HMAC-SHA-512-256
inline constexpr std::size_t kSignedSize = kHeaderSize + kPayloadSize;  // bytes the tag covers
inline constexpr std::size_t kPacketSize = kSignedSize + kTagSize;      // 200
inline constexpr std::size_t kNonceSize = 16;

using Bytes = std::array<std::uint8_t, kPacketSize>;
using Nonce = std::array<std::uint8_t, kNonceSize>;

enum class Role : std::uint8_t { kMaster = 1, kSlave = 2 };
enum class Kind : std::uint8_t { kHello = 1, kHelloAck = 2, kData = 3 };

// What the master asks the slave to do.
enum class Mode : std::uint8_t { kIdle = 0, kPreContact = 1, kGrasp = 2, kRelease = 3 };
// Whether MasterCommand::finger holds increments since the previous packet or absolute targets.
enum class CommandKind : std::uint8_t { kIncrements = 0, kTargets = 1 };
// What the slave reports it is doing.
enum class SlaveState : std::uint8_t {
    kIdle = 0, kFollowing = 1, kPreContact = 2, kGrasping = 3, kHolding = 4, kFault = 5
};
// Names for logs and telemetry viewers ("?" outside the enum).
const char* to_string(Mode m) noexcept;
const char* to_string(SlaveState s) noexcept;

// Finger order everywhere on the wire: F1, F2, F3, spread.
using control::kAxes;
using control::kFingers;
inline constexpr std::uint8_t kSelectMask = 0x0F;   // bit i = axis i (F1 F2 F3 spread)
inline constexpr std::uint8_t kContactMask = 0x07;  // bit i = finger i in contact

struct Header {
    Kind kind = Kind::kData;
    Role role = Role::kMaster;      // the sender's role
    std::uint64_t session = 0;      // 0 in handshake packets
    std::uint64_t seq = 0;          // per session for data, per attempt for handshakes
    rt::Nanos send_time = 0;        // sender's monotonic clock
    std::uint64_t echo_seq = 0;     // last seq the sender received from its peer (0: none)
    rt::Nanos echo_time = 0;        // that packet's send_time, in the peer's clock
    rt::Nanos echo_hold = 0;        // how long the sender held it before this send
};

// The haptic loop's lineage (issue 16 §1, docs/performance.md): which Falcon sample a force
// reflects. The master stamps the grip sample the command was computed from; the slave keeps the
// stamps with the set-points, the strain reading that answers them and the report, and adds the
// time it held them, per stage, in its own clock (durations only: no cross-box offset needed).
struct Lineage {
    rt::Nanos grip = 0;     // master's loop clock: falcon-io's tick of the grip sample; 0: none
    rt::Nanos command = 0;  // master's loop clock: master-link's tick that sent the command (≥ grip)
    // report only, the slave's clock, each < 2^32 ns (4.3 s)
    std::uint32_t slave_control_ns = 0;  // command taken (slave-link) -> its set-points sent (hand-io)
    std::uint32_t can_ns = 0;            // set-points sent -> the strain reading answering them collected
    std::uint32_t slave_report_ns = 0;   // that reading collected -> the report carrying it sent
    friend bool operator==(const Lineage&, const Lineage&) = default;
};

// A command's lineage: the grip sample it was computed from, sent at tick `now`. In real time a
// control tick that runs late may already find the next tick's grip sample (falcon-io on the
// other CPU is on time): the command left no earlier than that sample, so its stamp is the later
// of the two (the decoder refuses a command stamped before its grip; the soak of 24 December
// 2026 lost 3 492 commands that way on the slave, as "malformed").
inline Lineage command_lineage(rt::Nanos grip, rt::Nanos now) noexcept {
    Lineage l;
    if (grip == 0) return l;
    l.grip = grip;
    l.command = now > grip ? now : grip;
    return l;
}

struct MasterCommand {
    Mode mode = Mode::kIdle;
    std::uint8_t select = 0;
    CommandKind command = CommandKind::kTargets;
    std::array<double, kAxes> finger{};  // rad: increments or targets
    double k_p = 0.0;                    // rad/m (SI; the paper's °/m is converted in rt/config)
    Lineage lineage;                     // grip and command only (the slave's durations are zero)
};

struct SlaveReport {
    SlaveState state = SlaveState::kIdle;
    std::uint8_t contact = 0;
    std::array<double, kFingers> force{};  // N
    std::array<double, kAxes> angle{};     // rad
    double k_s = 0.0;                      // N·m/radⁿ (Hunt-Crossley stiffness, SI)
    double k_s_rel_std = 0.0;              // 1-sigma relative std of k_s (the Eq. 6 mean); 0 without k_s
    Lineage lineage;                       // of the strain reading the forces come from
};

struct HelloBody {
    Nonce initiator{};
};

struct HelloAckBody {
    Nonce initiator{};  // echoed from the hello it answers
    Nonce responder{};
};

struct Packet {
    Header header;
    // Exactly one of these is meaningful, chosen by header.kind and, for data, header.role.
    HelloBody hello;
    HelloAckBody ack;
    MasterCommand command;
    SlaveReport report;
};

enum class DecodeStatus : std::uint8_t { kOk, kMalformed, kWrongVersion };

// Writes the signed part (bytes 0..167); the tag bytes are left to the authenticator.
void encode(const Packet& p, Bytes& out) noexcept;

// Structural checks that need no key: length, magic, version, known kind and role, zero reserved
// header bytes. Cheap enough to run before the tag is verified.
DecodeStatus check_header(const std::uint8_t* data, std::size_t len) noexcept;

// Full decode of a packet that passed check_header (and, in the link, authentication): payload
// enums in range, reserved bytes zero, every number finite and in its range.
DecodeStatus decode(const std::uint8_t* data, std::size_t len, Packet* out) noexcept;

// Header fields the endpoint needs before it can choose a key; only valid after check_header.
inline Kind peek_kind(const std::uint8_t* p) noexcept { return static_cast<Kind>(p[3]); }
inline Role peek_role(const std::uint8_t* p) noexcept { return static_cast<Role>(p[4]); }
inline std::uint64_t peek_u64(const std::uint8_t* p) noexcept {
    std::uint64_t v = 0;
    for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
    return v;
}
inline std::uint64_t peek_session(const std::uint8_t* p) noexcept { return peek_u64(p + 8); }
inline std::uint64_t peek_seq(const std::uint8_t* p) noexcept { return peek_u64(p + 16); }

}  // namespace teleop::link
