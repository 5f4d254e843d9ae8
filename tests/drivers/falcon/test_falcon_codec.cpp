// Packet codec and receive buffer: known vectors, extremes, flags, resynchronisation.
#include "tests/support/cmocka.hpp"

#include <cstring>
#include <vector>

#include "drivers/falcon/codec.hpp"
#include "drivers/falcon/frame_buffer.hpp"

using namespace teleop::falcon;

static void zero_command_is_3c_41x14_3e(void**) {
    Frame f{};
    encode_command(Command{}, f);
    assert_int_equal(f[0], 0x3C);
    for (int i = 1; i <= 14; ++i) assert_int_equal(f[static_cast<std::size_t>(i)], 0x41);
    assert_int_equal(f[15], 0x3E);
}

static void motor_words_are_lsn_first(void**) {
    Command c;
    c.motor = {0x1234, -1, static_cast<std::int16_t>(-32768)};
    Frame f{};
    encode_command(c, f);
    // 0x1234 → nibbles 4,3,2,1 → 'E','D','C','B'
    const std::uint8_t m0[4] = {'E', 'D', 'C', 'B'};
    assert_memory_equal(&f[1], m0, 4);
    for (int i = 5; i <= 8; ++i) assert_int_equal(f[static_cast<std::size_t>(i)], 'P');  // 0xFFFF
    const std::uint8_t m2[4] = {'A', 'A', 'A', 'I'};                                   // 0x8000
    assert_memory_equal(&f[9], m2, 4);
    Command back;
    assert_int_equal(static_cast<int>(decode_command(f.data(), back)), 0);
    assert_int_equal(back.motor[0], 0x1234);
    assert_int_equal(back.motor[1], -1);
    assert_int_equal(back.motor[2], -32768);
}

static void extremes_round_trip(void**) {
    const std::int16_t values[] = {0, 1, -1, 4095, -4095, 32767, -32768, 0x0F0F, -1463};
    for (std::int16_t a : values)
        for (std::int16_t b : values) {
            Reply r;
            r.encoder = {a, b, static_cast<std::int16_t>(-a)};
            r.buttons = 0x0F;
            r.homed = 0x07;
            Frame f{};
            encode_reply(r, f);
            Reply d;
            assert_int_equal(static_cast<int>(decode_reply(f.data(), d)), 0);
            assert_int_equal(d.encoder[0], a);
            assert_int_equal(d.encoder[1], b);
            assert_int_equal(d.encoder[2], static_cast<std::int16_t>(-a));
        }
}

static void leds_and_homing_flags(void**) {
    Command c;
    c.homing_mode = true;
    c.leds = kLedRed;
    Frame f{};
    encode_command(c, f);
    assert_int_equal(f[13], 0x41 + 0x01 + 0x08);
    c.homing_mode = false;
    c.leds = kLedGreen | kLedBlue;
    encode_command(c, f);
    assert_int_equal(f[13], 0x41 + 0x06);
    c.leds = 0xF0;  // unknown bits never reach the wire
    encode_command(c, f);
    assert_int_equal(f[13], 0x41);
}

static void buttons_and_homed_flags(void**) {
    for (int buttons = 0; buttons < 16; ++buttons)
        for (int homed = 0; homed < 8; ++homed) {
            Reply r;
            r.buttons = static_cast<std::uint8_t>(buttons);
            r.homed = static_cast<std::uint8_t>(homed);
            Frame f{};
            encode_reply(r, f);
            assert_int_equal(f[13], 0x41 + (homed << 4) + buttons);  // may exceed 'P'
            Reply d;
            assert_int_equal(static_cast<int>(decode_reply(f.data(), d)), 0);
            assert_int_equal(d.buttons, buttons);
            assert_int_equal(d.homed, homed);
            assert_int_equal(d.all_homed(), homed == 7);
        }
}

static void malformed_frames_rejected(void**) {
    Frame f{};
    encode_reply(Reply{}, f);
    Reply d;
    Frame g = f;
    g[0] = 'x';
    assert_int_equal(static_cast<int>(decode_reply(g.data(), d)), static_cast<int>(FrameError::bad_start));
    g = f;
    g[15] = 'A';
    assert_int_equal(static_cast<int>(decode_reply(g.data(), d)), static_cast<int>(FrameError::bad_end));
    g = f;
    g[5] = 'Q';
    assert_int_equal(static_cast<int>(decode_reply(g.data(), d)), static_cast<int>(FrameError::bad_nibble));
    g = f;
    g[13] = 0x40;
    assert_int_equal(static_cast<int>(decode_reply(g.data(), d)), static_cast<int>(FrameError::bad_flags));
    // PR #30's ghost: '>' left in the status slot must not decode as homing 7 / grip 13.
    g = f;
    g[13] = '>';
    assert_int_not_equal(static_cast<int>(decode_reply(g.data(), d)), 0);
}

static Frame reply_frame(std::int16_t e0) {
    Reply r;
    r.encoder = {e0, static_cast<std::int16_t>(e0 + 1), static_cast<std::int16_t>(e0 + 2)};
    Frame f{};
    encode_reply(r, f);
    return f;
}

static void buffer_split_and_merged(void**) {
    FrameBuffer fb;
    const Frame a = reply_frame(100), b = reply_frame(-200);
    Frame out{};
    fb.push(a.data(), 14);  // the 14 + 2 split of PR #30
    assert_false(fb.pop(out));
    fb.push(a.data() + 14, 2);
    assert_true(fb.pop(out));
    assert_memory_equal(out.data(), a.data(), 16);
    std::vector<std::uint8_t> two(a.begin(), a.end());
    two.insert(two.end(), b.begin(), b.end());
    fb.push(two.data(), two.size());
    assert_true(fb.pop(out));
    assert_memory_equal(out.data(), a.data(), 16);
    assert_true(fb.pop(out));
    assert_memory_equal(out.data(), b.data(), 16);
    assert_false(fb.pop(out));
    assert_int_equal(fb.counters().discarded_bytes, 0);
    // byte-by-byte delivery
    for (std::size_t i = 0; i < 16; ++i) {
        fb.push(&b[i], 1);
        assert_int_equal(fb.pop(out), i == 15);
    }
}

static void buffer_resynchronises_on_garbage(void**) {
    FrameBuffer fb;
    const Frame a = reply_frame(7);
    // stray bytes, a stray '<', a truncated frame, then a good frame
    std::vector<std::uint8_t> s = {0x00, 0xFF, '>', '<', 'A', 'B'};
    s.insert(s.end(), a.begin(), a.begin() + 9);  // partial frame cut by a fault
    s.insert(s.end(), a.begin(), a.end());
    fb.push(s.data(), s.size());
    Frame out{};
    assert_true(fb.pop(out));
    assert_memory_equal(out.data(), a.data(), 16);
    assert_false(fb.pop(out));
    assert_int_equal(fb.pending(), 0);
    assert_int_equal(fb.counters().discarded_bytes, 6 + 9);
    assert_int_equal(fb.counters().rejected_candidates, 2);
}

static void buffer_survives_random_noise(void**) {
    FrameBuffer fb;
    std::uint32_t x = 12345;
    auto rnd = [&] { x = x * 1664525u + 1013904223u; return static_cast<std::uint8_t>(x >> 24); };
    Frame out{};
    int good = 0;
    const Frame a = reply_frame(-1463);
    for (int round = 0; round < 2000; ++round) {
        std::uint8_t junk[40];
        const std::size_t n = rnd() % 40;
        for (std::size_t i = 0; i < n; ++i) junk[i] = rnd();
        fb.push(junk, n);
        while (fb.pop(out)) {
            Reply d;
            assert_int_equal(static_cast<int>(decode_reply(out.data(), d)), 0);  // only valid frames
        }
        fb.push(a.data(), a.size());
        while (fb.pop(out)) {
            Reply d;
            assert_int_equal(static_cast<int>(decode_reply(out.data(), d)), 0);
            if (d.encoder[0] == -1463) ++good;
        }
    }
    // Noise may eat a frame that follows it only if it left a plausible partial '<' prefix
    // that absorbs the real frame's first bytes; that must stay rare.
    assert_true(good > 1900);
}

static void buffer_overflow_keeps_newest(void**) {
    FrameBuffer fb;
    std::vector<std::uint8_t> junk(2000, 0x55);
    fb.push(junk.data(), junk.size());
    assert_true(fb.pending() <= FrameBuffer::kCapacity);
    const Frame a = reply_frame(3);
    fb.push(a.data(), a.size());
    Frame out{};
    assert_true(fb.pop(out));
    assert_true(fb.counters().overflow_bytes > 0);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(zero_command_is_3c_41x14_3e), cmocka_unit_test(motor_words_are_lsn_first),
        cmocka_unit_test(extremes_round_trip),         cmocka_unit_test(leds_and_homing_flags),
        cmocka_unit_test(buttons_and_homed_flags),     cmocka_unit_test(malformed_frames_rejected),
        cmocka_unit_test(buffer_split_and_merged),     cmocka_unit_test(buffer_resynchronises_on_garbage),
        cmocka_unit_test(buffer_survives_random_noise), cmocka_unit_test(buffer_overflow_keeps_newest),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
