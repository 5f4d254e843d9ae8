#include "drivers/barrett/puck.hpp"

namespace teleop::barrett {
namespace {

std::int32_t sign_extend(std::uint32_t v, int bits) noexcept {
    const std::uint32_t m = 1U << (bits - 1);
    v &= (bits == 32) ? 0xFFFFFFFFU : ((1U << bits) - 1U);
    return static_cast<std::int32_t>((v ^ m) - m);
}

std::int32_t le_value(const std::uint8_t* p, int n) noexcept {
    std::uint32_t v = 0;
    for (int i = n - 1; i >= 0; --i) v = (v << 8) | p[i];
    return sign_extend(v, 8 * n);
}

}  // namespace

const char* to_string(DecodeStatus s) noexcept {
    switch (s) {
        case DecodeStatus::kOk: return "ok";
        case DecodeStatus::kBadDlc: return "bad DLC";
        case DecodeStatus::kNotFromPuck: return "not from a puck";
        case DecodeStatus::kWrongGroup: return "wrong reply group";
        case DecodeStatus::kMissingSetBit: return "reply without the 0x80 bit";
        case DecodeStatus::kNonZeroPad: return "reply pad byte not zero";
        case DecodeStatus::kPropertyMismatch: return "reply for another property";
    }
    return "?";
}

can::Frame encode_get(std::uint32_t to, std::uint8_t prop) noexcept {
    can::Frame f;
    f.id = to & can::kSffMask;
    f.dlc = 1;
    f.data[0] = static_cast<std::uint8_t>(prop & 0x7F);
    return f;
}

can::Frame encode_set(std::uint32_t to, std::uint8_t prop, std::int32_t value, int dlc) noexcept {
    can::Frame f;
    f.id = to & can::kSffMask;
    f.dlc = static_cast<std::uint8_t>(dlc == 4 ? 4 : 6);
    f.data[0] = static_cast<std::uint8_t>(kSetBit | (prop & 0x7F));
    f.data[1] = 0;
    const auto u = static_cast<std::uint32_t>(value);
    for (int i = 0; i < f.dlc - 2; ++i) f.data[2 + i] = static_cast<std::uint8_t>(u >> (8 * i));
    return f;
}

void pack22(std::int32_t v, std::uint8_t* out, bool set_bit7) noexcept {
    const auto u = static_cast<std::uint32_t>(v) & 0x3FFFFFU;
    out[0] = static_cast<std::uint8_t>(((u >> 16) & 0x3FU) | (set_bit7 ? 0x80U : 0U));
    out[1] = static_cast<std::uint8_t>(u >> 8);
    out[2] = static_cast<std::uint8_t>(u);
}

std::int32_t unpack22(const std::uint8_t* in) noexcept {
    const std::uint32_t u = (static_cast<std::uint32_t>(in[0] & 0x3FU) << 16) |
                            (static_cast<std::uint32_t>(in[1]) << 8) | in[2];
    return sign_extend(u, 22);
}

DecodeStatus decode_property_reply(const can::Frame& f, PropertyReply& out) noexcept {
    if (f.is_error() || f.is_extended() || f.is_remote()) return DecodeStatus::kNotFromPuck;
    const IdFields id = split_id(f.id);
    if (!id.group || id.from < kMinPuckId) return DecodeStatus::kNotFromPuck;
    if (id.to != kGroupReply) return DecodeStatus::kWrongGroup;
    if (f.dlc != 4 && f.dlc != 6) return DecodeStatus::kBadDlc;
    if ((f.data[0] & kSetBit) == 0) return DecodeStatus::kMissingSetBit;
    if (f.data[1] != 0) return DecodeStatus::kNonZeroPad;
    out.from = id.from;
    out.prop = static_cast<std::uint8_t>(f.data[0] & 0x7F);
    out.value = le_value(f.data + 2, f.dlc - 2);
    return DecodeStatus::kOk;
}

DecodeStatus decode_position_reply(const can::Frame& f, PositionReply& out) noexcept {
    if (f.is_error() || f.is_extended() || f.is_remote()) return DecodeStatus::kNotFromPuck;
    const IdFields id = split_id(f.id);
    if (!id.group || id.from < kMinPuckId) return DecodeStatus::kNotFromPuck;
    if (id.to != kGroupPosition) return DecodeStatus::kWrongGroup;
    if (f.dlc != 3 && f.dlc != 6) return DecodeStatus::kBadDlc;
    out.from = id.from;
    out.motor = unpack22(f.data);
    out.has_secondary = f.dlc == 6;
    out.secondary = out.has_secondary ? unpack22(f.data + 3) : 0;
    return DecodeStatus::kOk;
}

can::Frame encode_property_reply(int from, std::uint8_t prop, std::int32_t value, int dlc) noexcept {
    return encode_set(group_id(from, kGroupReply), prop, value, dlc);
}

can::Frame encode_position_reply(int from, std::int32_t motor, const std::int32_t* secondary,
                                 bool set_bit7) noexcept {
    can::Frame f;
    f.id = group_id(from, kGroupPosition);
    f.dlc = secondary ? 6 : 3;
    pack22(motor, f.data, set_bit7);
    if (secondary) pack22(*secondary, f.data + 3, set_bit7);
    return f;
}

bool parse_request(const can::Frame& f, Request& out) noexcept {
    if (f.is_error() || f.is_extended() || f.is_remote() || f.dlc == 0 || f.dlc > 8) return false;
    out.prop = static_cast<std::uint8_t>(f.data[0] & 0x7F);
    out.is_set = (f.data[0] & kSetBit) != 0;
    out.value = 0;
    if (!out.is_set) return true;
    // DLC 5 (24-bit) is known only from OWD's log decoder; accepted and sign-extended likewise.
    if (f.dlc < 4 || f.dlc > 6) return false;
    out.value = le_value(f.data + 2, f.dlc - 2);
    return true;
}

can::Frame encode_packed_torque(std::uint32_t to, std::uint8_t prop_t, const std::int32_t t[4]) noexcept {
    can::Frame f;
    f.id = to & can::kSffMask;
    f.dlc = 8;
    f.data[0] = static_cast<std::uint8_t>(kSetBit | (prop_t & 0x7F));
    std::uint64_t acc = 0;
    for (int k = 0; k < 4; ++k) {
        std::int32_t v = t[k];
        if (v > kMaxPackedTorque) v = kMaxPackedTorque;
        if (v < -kMaxPackedTorque) v = -kMaxPackedTorque;
        acc = (acc << 14) | (static_cast<std::uint32_t>(v) & 0x3FFFU);
    }
    for (int i = 0; i < 7; ++i) f.data[1 + i] = static_cast<std::uint8_t>(acc >> (8 * (6 - i)));
    return f;
}

bool decode_packed_torque(const can::Frame& f, std::int32_t t[4]) noexcept {
    if (f.dlc != 8 || (f.data[0] & kSetBit) == 0) return false;
    std::uint64_t acc = 0;
    for (int i = 0; i < 7; ++i) acc = (acc << 8) | f.data[1 + i];
    for (int k = 3; k >= 0; --k) {
        t[k] = sign_extend(static_cast<std::uint32_t>(acc & 0x3FFFU), 14);
        acc >>= 14;
    }
    return true;
}

}  // namespace teleop::barrett
