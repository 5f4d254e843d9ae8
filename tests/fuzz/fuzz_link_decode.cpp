// The link's decoders on raw bytes, with no MAC in the way: check_header and decode on any
// datagram (length, magic, version, kinds, roles, reserved bytes, payload enums, NaN, ranges), a
// decoded packet re-encoded must give back the same signed bytes (decode accepts only what encode
// writes), and the tag check itself on raw bytes: Mac::verify and verify agree, and a tag never
// verifies unless it is the one sign() computes.
#include <cstdint>
#include <cstring>

#include "ipc/link/auth.hpp"
#include "ipc/link/wire.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace teleop::link;

namespace {
Key test_key() {
    std::array<std::uint8_t, kKeySize> raw{};
    raw.fill(0x5A);
    return Key(raw);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const Key key = test_key();
    static const Mac mac(key);
    const DecodeStatus h = check_header(data, size);
    Packet p;
    const DecodeStatus d = decode(data, size, &p);
    if (h != DecodeStatus::kOk) FUZZ_REQUIRE(d != DecodeStatus::kOk);
    if (d == DecodeStatus::kOk) {
        FUZZ_REQUIRE(size == kPacketSize);
        Bytes b{};
        encode(p, b);
        FUZZ_REQUIRE(std::memcmp(b.data(), data, kSignedSize) == 0);
    }
    if (size == kPacketSize) {
        const bool v = verify(data, key);
        FUZZ_REQUIRE(mac.verify(data) == v);
        Bytes b{};
        std::memcpy(b.data(), data, kPacketSize);
        mac.sign(b);
        FUZZ_REQUIRE(v == (std::memcmp(b.data() + kSignedSize, data + kSignedSize, kTagSize) == 0));
        FUZZ_REQUIRE(mac.verify(b.data()));
    }
    return 0;
}
