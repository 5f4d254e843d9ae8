#include "drivers/falcon/codec.hpp"

namespace teleop::falcon {
namespace {

void put_word(std::int16_t v, std::uint8_t* out) noexcept {
    const auto u = static_cast<std::uint16_t>(v);
    for (int i = 0; i < 4; ++i)
        out[i] = static_cast<std::uint8_t>(kNibbleBase + ((u >> (4 * i)) & 0x0F));
}

bool is_nibble(std::uint8_t b) noexcept { return b >= kNibbleBase && b <= kNibbleBase + 0x0F; }

std::int16_t get_word(const std::uint8_t* in) noexcept {
    std::uint16_t u = 0;
    for (int i = 0; i < 4; ++i)
        u = static_cast<std::uint16_t>(u | ((in[i] - kNibbleBase) & 0x0F) << (4 * i));
    return static_cast<std::int16_t>(u);
}

// Byte 13 of a reply carries 7 bits (buttons + homed), so it may run past 'P'.
bool reply_flags_ok(std::uint8_t b) noexcept { return b >= kNibbleBase && b <= kNibbleBase + 0x7F; }
bool command_flags_ok(std::uint8_t b) noexcept { return is_nibble(b); }

// Byte 14 is "not known or used"; anything but a frame delimiter is accepted so that a
// delimiter there still counts as misalignment.
bool byte14_ok(std::uint8_t b) noexcept { return b != kFrameStart && b != kFrameEnd; }

template <bool (*FlagsOk)(std::uint8_t)>
std::size_t valid_prefix(const std::uint8_t* in, std::size_t n) noexcept {
    for (std::size_t i = 0; i < n && i < kFrameSize; ++i) {
        const std::uint8_t b = in[i];
        bool ok;
        if (i == 0) ok = b == kFrameStart;
        else if (i <= 12) ok = is_nibble(b);
        else if (i == 13) ok = FlagsOk(b);
        else if (i == 14) ok = byte14_ok(b);
        else ok = b == kFrameEnd;
        if (!ok) return i;
    }
    return n;
}

FrameError classify(const std::uint8_t* in, std::size_t bad) noexcept {
    if (bad == 0) return FrameError::bad_start;
    if (bad == 15) return FrameError::bad_end;
    if (bad == 13 || bad == 14) return FrameError::bad_flags;
    (void)in;
    return FrameError::bad_nibble;
}

}  // namespace

const char* to_string(FrameError e) noexcept {
    switch (e) {
        case FrameError::none: return "ok";
        case FrameError::bad_start: return "frame does not start with '<'";
        case FrameError::bad_end: return "frame does not end with '>'";
        case FrameError::bad_nibble: return "payload byte outside 'A'..'P'";
        case FrameError::bad_flags: return "status/flags byte out of range";
    }
    return "unknown frame error";
}

std::size_t valid_reply_prefix(const std::uint8_t* in, std::size_t n) noexcept {
    return valid_prefix<reply_flags_ok>(in, n);
}

std::size_t valid_command_prefix(const std::uint8_t* in, std::size_t n) noexcept {
    return valid_prefix<command_flags_ok>(in, n);
}

void encode_command(const Command& c, Frame& out) noexcept {
    out[0] = kFrameStart;
    for (int m = 0; m < 3; ++m) put_word(c.motor[static_cast<std::size_t>(m)], &out[1 + 4 * static_cast<std::size_t>(m)]);
    const std::uint8_t flags = static_cast<std::uint8_t>(
        (c.homing_mode ? kHomingModeFlag : 0) | (c.leds & (kLedGreen | kLedBlue | kLedRed)));
    out[13] = static_cast<std::uint8_t>(kNibbleBase + flags);
    out[14] = kNibbleBase;  // unused by the firmware: value 0
    out[15] = kFrameEnd;
}

FrameError decode_command(const std::uint8_t* in, Command& out) noexcept {
    const std::size_t bad = valid_command_prefix(in, kFrameSize);
    if (bad != kFrameSize) return classify(in, bad);
    for (std::size_t m = 0; m < 3; ++m) out.motor[m] = get_word(&in[1 + 4 * m]);
    const std::uint8_t flags = static_cast<std::uint8_t>(in[13] - kNibbleBase);
    out.homing_mode = (flags & kHomingModeFlag) != 0;
    out.leds = static_cast<std::uint8_t>(flags & (kLedGreen | kLedBlue | kLedRed));
    return FrameError::none;
}

void encode_reply(const Reply& r, Frame& out) noexcept {
    out[0] = kFrameStart;
    for (std::size_t m = 0; m < 3; ++m) put_word(r.encoder[m], &out[1 + 4 * m]);
    out[13] = static_cast<std::uint8_t>(kNibbleBase + ((r.homed & kAllHomed) << 4) + (r.buttons & 0x0F));
    out[14] = byte14_ok(r.unknown14) ? r.unknown14 : kNibbleBase;
    out[15] = kFrameEnd;
}

FrameError decode_reply(const std::uint8_t* in, Reply& out) noexcept {
    const std::size_t bad = valid_reply_prefix(in, kFrameSize);
    if (bad != kFrameSize) return classify(in, bad);
    for (std::size_t m = 0; m < 3; ++m) out.encoder[m] = get_word(&in[1 + 4 * m]);
    const std::uint8_t status = static_cast<std::uint8_t>(in[13] - kNibbleBase);
    out.buttons = status & 0x0F;
    out.homed = (status >> 4) & kAllHomed;
    out.unknown14 = in[14];
    return FrameError::none;
}

}  // namespace teleop::falcon
