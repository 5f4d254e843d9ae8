// One classic CAN frame as every layer here sees it, and what it costs on the wire. The id uses
// linux/can.h's flag bits so the SocketCAN backend passes struct can_frame ids straight through.
#pragma once

#include <cstdint>

namespace teleop::can {

inline constexpr std::uint32_t kSffMask = 0x000007FFU;
inline constexpr std::uint32_t kEffMask = 0x1FFFFFFFU;
inline constexpr std::uint32_t kEffFlag = 0x80000000U;
inline constexpr std::uint32_t kRtrFlag = 0x40000000U;
inline constexpr std::uint32_t kErrFlag = 0x20000000U;

struct Frame {
    std::uint32_t id = 0;  // 11-bit id (or 29-bit with kEffFlag), flags as in linux/can.h
    std::uint8_t dlc = 0;  // 0..8
    std::uint8_t data[8] = {};

    bool is_error() const noexcept { return (id & kErrFlag) != 0; }
    bool is_extended() const noexcept { return (id & kEffFlag) != 0; }
    bool is_remote() const noexcept { return (id & kRtrFlag) != 0; }
    std::uint32_t raw_id() const noexcept { return id & (is_extended() ? kEffMask : kSffMask); }
};

bool operator==(const Frame& a, const Frame& b) noexcept;

// Bit-times of a data frame including the 3-bit intermission, without stuffing (47 + 8n for a
// standard frame, 67 + 8n extended).
int frame_bits_unstuffed(const Frame& f) noexcept;
// Worst case over all payloads: one stuff bit per 4 bits after the first 5 of the stuffed region
// (SOF..CRC, 34 + 8n bits standard) -- Tindell/Davis bound: 47 + 8n + floor((33 + 8n) / 4).
int frame_bits_worst_case(const Frame& f) noexcept;
// The bits this frame really takes: stuff bits counted on its own bit pattern and CRC-15.
int frame_bits_exact(const Frame& f) noexcept;
// CAN CRC-15 (polynomial 0x4599) over the frame's SOF..data bits.
std::uint16_t frame_crc15(const Frame& f) noexcept;

}  // namespace teleop::can
