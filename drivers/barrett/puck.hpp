// Barrett puck protocol codec (shared/docs/barretthand-can.md §1-2): 11-bit ids [G FFFFF TTTTT],
// GET (DLC 1), SET (DLC 4 = 16-bit, DLC 6 = 32-bit, little-endian after a zero pad byte), property
// replies to group 6 (sign-extended from the top byte received), packed 22-bit positions to group 3
// (3 bytes, or 6 with the secondary encoder), and the packed 14-bit torque frame. Pure functions on
// can::Frame; no allocation, no state.
#pragma once

#include <cstdint>

#include "drivers/can/frame.hpp"

namespace teleop::barrett {

inline constexpr int kHostId = 0;
inline constexpr int kF1 = 11, kF2 = 12, kF3 = 13, kSpread = 14;
inline constexpr int kFirstHandId = kF1;
inline constexpr int kMinPuckId = 1, kMaxPuckId = 31;

inline constexpr int kGroupAll = 0;
inline constexpr int kGroupPosition = 3;   // replies to GET P (packed 22-bit)
inline constexpr int kGroupHand = 5;       // whole hand, pucks 11-14
inline constexpr int kGroupReply = 6;      // replies to ordinary GETs
inline constexpr int kGroupSecondary = 7;  // separate secondary-encoder replies

inline constexpr std::uint32_t kGroupBit = 0x400;
inline constexpr std::uint8_t kSetBit = 0x80;

constexpr std::uint32_t directed_id(int from, int to) {
    return (static_cast<std::uint32_t>(from & 0x1F) << 5) | static_cast<std::uint32_t>(to & 0x1F);
}
constexpr std::uint32_t group_id(int from, int group) {
    return kGroupBit | directed_id(from, group);
}

struct IdFields {
    bool group;
    int from;
    int to;  // node id, or group number when `group`
};
constexpr IdFields split_id(std::uint32_t id) {
    return IdFields{(id & kGroupBit) != 0, static_cast<int>((id >> 5) & 0x1F),
                    static_cast<int>(id & 0x1F)};
}

// Host requests. `to` is a full 11-bit id: directed_id(kHostId, puck) or group_id(kHostId, g).
can::Frame encode_get(std::uint32_t to, std::uint8_t prop) noexcept;
// dlc 4 sends the low 16 bits, dlc 6 all 32; any other dlc is treated as 6.
can::Frame encode_set(std::uint32_t to, std::uint8_t prop, std::int32_t value, int dlc) noexcept;

// 22-bit two's complement, MSB first; bit 7 of the top byte set as real pucks send it.
void pack22(std::int32_t v, std::uint8_t* out, bool set_bit7) noexcept;
std::int32_t unpack22(const std::uint8_t* in) noexcept;  // masks bits 7..6 of the top byte

enum class DecodeStatus : std::uint8_t {
    kOk,
    kBadDlc,          // a length the form does not have
    kNotFromPuck,     // group bit clear, or FROM outside 1..31
    kWrongGroup,      // not the reply group this decoder reads
    kMissingSetBit,   // property reply without 0x80
    kNonZeroPad,      // byte 1 of a property reply must be 0
    kPropertyMismatch,
};
const char* to_string(DecodeStatus s) noexcept;

struct PropertyReply {
    int from;
    std::uint8_t prop;
    std::int32_t value;
};
DecodeStatus decode_property_reply(const can::Frame& f, PropertyReply& out) noexcept;

struct PositionReply {
    int from;
    std::int32_t motor;
    bool has_secondary;
    std::int32_t secondary;
};
DecodeStatus decode_position_reply(const can::Frame& f, PositionReply& out) noexcept;

// Puck-side encoders (the emulator uses them; tests use them as vectors' inverse).
can::Frame encode_property_reply(int from, std::uint8_t prop, std::int32_t value, int dlc) noexcept;
can::Frame encode_position_reply(int from, std::int32_t motor, const std::int32_t* secondary,
                                 bool set_bit7) noexcept;

// A request as a puck reads it.
struct Request {
    bool is_set;
    std::uint8_t prop;
    std::int32_t value;  // sign-extended (SET only)
};
// Returns false for a frame no puck accepts: DLC 0, SET with a DLC other than 4/5/6 or a GET
// carrying the set bit with too few bytes.
bool parse_request(const can::Frame& f, Request& out) noexcept;

// Packed torque: 0x80|T, then four 14-bit values MSB-first in bytes 1..7, saturated to ±8191;
// puck k (PIDX k+1) takes value k.
inline constexpr std::int32_t kMaxPackedTorque = 8191;
can::Frame encode_packed_torque(std::uint32_t to, std::uint8_t prop_t, const std::int32_t t[4]) noexcept;
bool decode_packed_torque(const can::Frame& f, std::int32_t t[4]) noexcept;

}  // namespace teleop::barrett
