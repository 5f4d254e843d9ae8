// The Falcon's receive path on arbitrary bytes: the 16-byte frame buffer fed IN packets of any
// size (split, merged, stray bytes, overflow), every frame it hands out decoded and re-encoded.
// Properties: a frame handed out always decodes (the buffer's prefix check and the decoder agree),
// re-encoding gives back the same values, and every byte pushed is accounted for exactly once
// (a frame, discarded while resynchronising, dropped on overflow, or still pending).
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>
#include <vector>

#include "drivers/falcon/codec.hpp"
#include "drivers/falcon/frame_buffer.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace teleop::falcon;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    FuzzedDataProvider in(data, size);
    const bool commands = in.ConsumeBool();  // the emulator's side reads commands
    FrameBuffer buf(commands ? valid_command_prefix : valid_reply_prefix);
    std::uint64_t pushed = 0;
    while (in.remaining_bytes() > 0) {
        const std::size_t n = in.ConsumeIntegralInRange<std::size_t>(0, 700);
        const std::vector<std::uint8_t> piece = in.ConsumeBytes<std::uint8_t>(n);
        buf.push(piece.data(), piece.size());
        pushed += piece.size();
        const int pops = in.ConsumeIntegralInRange<int>(0, 40);
        Frame f;
        for (int i = 0; i < pops && buf.pop(f); ++i) {
            Frame g{};
            if (commands) {
                Command c;
                FUZZ_REQUIRE(decode_command(f.data(), c) == FrameError::none);
                encode_command(c, g);
                Command back;
                FUZZ_REQUIRE(decode_command(g.data(), back) == FrameError::none);
                FUZZ_REQUIRE(back.motor == c.motor && back.homing_mode == c.homing_mode && back.leds == c.leds);
            } else {
                Reply r;
                FUZZ_REQUIRE(decode_reply(f.data(), r) == FrameError::none);
                encode_reply(r, g);
                Reply back;
                FUZZ_REQUIRE(decode_reply(g.data(), back) == FrameError::none);
                FUZZ_REQUIRE(back.encoder == r.encoder && back.buttons == r.buttons && back.homed == r.homed);
            }
        }
        const FrameBufferCounters& c = buf.counters();
        FUZZ_REQUIRE(buf.pending() <= FrameBuffer::kCapacity);
        FUZZ_REQUIRE(pushed == 16 * c.frames + c.discarded_bytes + c.overflow_bytes + buf.pending());
    }
    // The decoders on the raw input too (any 16 bytes, not only what the buffer accepts).
    if (size >= kFrameSize) {
        Reply r;
        Command c;
        (void)to_string(decode_reply(data, r));
        (void)to_string(decode_command(data, c));
        FUZZ_REQUIRE(valid_reply_prefix(data, kFrameSize) <= kFrameSize);
    }
    return 0;
}
