// The Barrett puck codec on arbitrary CAN frames: every decoder on the same frame (what the hand
// driver and the emulated pucks do with whatever is on the bus), and each decoded value re-encoded
// must decode to itself (the codec's inverse pairs, docs/barretthand.md).
#include <cstdint>
#include <cstring>

#include "drivers/barrett/puck.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace teleop;
using namespace teleop::barrett;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 5) return 0;
    can::Frame f;
    f.id = static_cast<std::uint32_t>(data[0]) | (static_cast<std::uint32_t>(data[1]) << 8) |
           (static_cast<std::uint32_t>(data[2]) << 16) | (static_cast<std::uint32_t>(data[3]) << 24);
    f.dlc = static_cast<std::uint8_t>(data[4] % 9);  // the bus layer never hands out dlc > 8
    std::memcpy(f.data, data + 5, size - 5 < 8 ? size - 5 : 8);

    PropertyReply pr{};
    if (decode_property_reply(f, pr) == DecodeStatus::kOk) {
        FUZZ_REQUIRE(pr.from >= kMinPuckId && pr.from <= kMaxPuckId);
        const can::Frame g = encode_property_reply(pr.from, pr.prop, pr.value, f.dlc);
        PropertyReply back{};
        FUZZ_REQUIRE(decode_property_reply(g, back) == DecodeStatus::kOk);
        FUZZ_REQUIRE(back.from == pr.from && back.prop == pr.prop && back.value == pr.value);
    }
    PositionReply pos{};
    if (decode_position_reply(f, pos) == DecodeStatus::kOk) {
        FUZZ_REQUIRE(pos.motor >= -(1 << 21) && pos.motor < (1 << 21));
        const can::Frame g = encode_position_reply(pos.from, pos.motor,
                                                   pos.has_secondary ? &pos.secondary : nullptr, true);
        PositionReply back{};
        FUZZ_REQUIRE(decode_position_reply(g, back) == DecodeStatus::kOk);
        FUZZ_REQUIRE(back.motor == pos.motor && back.has_secondary == pos.has_secondary);
        FUZZ_REQUIRE(!pos.has_secondary || back.secondary == pos.secondary);
    }
    Request rq{};
    if (parse_request(f, rq)) {
        FUZZ_REQUIRE(f.dlc >= 1);
        if (rq.is_set) {
            const can::Frame g = encode_set(f.id, rq.prop, rq.value, f.dlc == 4 ? 4 : 6);
            Request back{};
            FUZZ_REQUIRE(parse_request(g, back) && back.is_set && back.prop == rq.prop);
        }
    }
    std::int32_t t[4];
    if (decode_packed_torque(f, t)) {
        for (std::int32_t v : t) FUZZ_REQUIRE(v >= -kMaxPackedTorque - 1 && v <= kMaxPackedTorque);
        const can::Frame g = encode_packed_torque(f.id, static_cast<std::uint8_t>(f.data[0] & 0x7F), t);
        std::int32_t back[4];
        FUZZ_REQUIRE(decode_packed_torque(g, back));
        for (int i = 0; i < 4; ++i) FUZZ_REQUIRE(back[i] == t[i] || (t[i] == -8192 && back[i] == -8191));
    }
    (void)to_string(DecodeStatus::kOk);
    return 0;
}
