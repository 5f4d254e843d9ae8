// The Novint SDK / nVent firmware's 16-byte frames (fact sheet §3): '<', 14 payload bytes each
// value + 0x41, '>'. Motor commands and encoder counts are int16 sent as four nibbles, least
// significant first. Both directions are here because the emulator speaks the other side.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace teleop::falcon {

inline constexpr std::size_t kFrameSize = 16;
inline constexpr std::uint8_t kFrameStart = 0x3C;  // '<'
inline constexpr std::uint8_t kFrameEnd = 0x3E;    // '>'
inline constexpr std::uint8_t kNibbleBase = 0x41;  // 'A'

// Command byte 13 flags.
inline constexpr std::uint8_t kHomingModeFlag = 0x01;
inline constexpr std::uint8_t kLedGreen = 0x02;
inline constexpr std::uint8_t kLedBlue = 0x04;
inline constexpr std::uint8_t kLedRed = 0x08;

// Reply byte 13: bits 0-3 grip buttons, bits 4-6 homed flag of axis 1 (top), 2 (right), 3 (left).
inline constexpr std::uint8_t kButtonPlus = 0x01;     // far right
inline constexpr std::uint8_t kButtonForward = 0x02;  // centre "forward"
inline constexpr std::uint8_t kButtonCenter = 0x04;   // centre "circle"
inline constexpr std::uint8_t kButtonMinus = 0x08;    // far left
inline constexpr std::uint8_t kAllHomed = 0x07;

struct Command {
    std::array<std::int16_t, 3> motor{};
    bool homing_mode = false;
    std::uint8_t leds = 0;  // kLed* bits
};

struct Reply {
    std::array<std::int16_t, 3> encoder{};
    std::uint8_t buttons = 0;     // kButton* bits
    std::uint8_t homed = 0;       // bit i = axis i+1 homed
    std::uint8_t unknown14 = 0;   // reply byte 14, meaning unknown (kept, not interpreted)
    bool all_homed() const noexcept { return (homed & kAllHomed) == kAllHomed; }
};

using Frame = std::array<std::uint8_t, kFrameSize>;

enum class FrameError : std::uint8_t { none, bad_start, bad_end, bad_nibble, bad_flags };
const char* to_string(FrameError e) noexcept;

void encode_command(const Command& c, Frame& out) noexcept;
FrameError decode_command(const std::uint8_t* in, Command& out) noexcept;  // emulator side
void encode_reply(const Reply& r, Frame& out) noexcept;                    // emulator side
FrameError decode_reply(const std::uint8_t* in, Reply& out) noexcept;

// Checks the first n (≤ 16) bytes of a would-be reply frame; returns the index of the first
// byte that cannot belong to a reply, or n if all could. Used to resynchronise early.
std::size_t valid_reply_prefix(const std::uint8_t* in, std::size_t n) noexcept;
std::size_t valid_command_prefix(const std::uint8_t* in, std::size_t n) noexcept;

}  // namespace teleop::falcon
