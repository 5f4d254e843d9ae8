#include "drivers/can/frame.hpp"

namespace teleop::can {
namespace {

// Writes the frame's SOF..data bits (the part the CRC covers) into bits[], returns the count.
int header_and_data_bits(const Frame& f, std::uint8_t* bits) noexcept {
    int n = 0;
    auto put = [&](std::uint32_t v, int width) {
        for (int i = width - 1; i >= 0; --i) bits[n++] = static_cast<std::uint8_t>((v >> i) & 1U);
    };
    const int dlc = f.dlc > 8 ? 8 : f.dlc;
    const std::uint32_t rtr = f.is_remote() ? 1U : 0U;
    put(0, 1);  // SOF
    if (f.is_extended()) {
        const std::uint32_t id = f.id & kEffMask;
        put(id >> 18, 11);
        put(1, 1);  // SRR
        put(1, 1);  // IDE
        put(id & 0x3FFFFU, 18);
        put(rtr, 1);
        put(0, 2);  // r1 r0
    } else {
        put(f.id & kSffMask, 11);
        put(rtr, 1);
        put(0, 1);  // IDE
        put(0, 1);  // r0
    }
    put(f.dlc & 0xFU, 4);
    if (!f.is_remote())
        for (int i = 0; i < dlc; ++i) put(f.data[i], 8);
    return n;
}

int payload_bytes(const Frame& f) noexcept {
    if (f.is_remote()) return 0;
    return f.dlc > 8 ? 8 : f.dlc;
}

}  // namespace

bool operator==(const Frame& a, const Frame& b) noexcept {
    if (a.id != b.id || a.dlc != b.dlc) return false;
    const int n = a.dlc > 8 ? 8 : a.dlc;
    for (int i = 0; i < n; ++i)
        if (a.data[i] != b.data[i]) return false;
    return true;
}

std::uint16_t frame_crc15(const Frame& f) noexcept {
    std::uint8_t bits[160];
    const int n = header_and_data_bits(f, bits);
    std::uint16_t crc = 0;
    for (int i = 0; i < n; ++i) {
        const bool next = (bits[i] != 0) != ((crc >> 14) & 1U);
        crc = static_cast<std::uint16_t>((crc << 1) & 0x7FFFU);
        if (next) crc ^= 0x4599U;
    }
    return crc;
}

int frame_bits_unstuffed(const Frame& f) noexcept {
    return (f.is_extended() ? 67 : 47) + 8 * payload_bytes(f);
}

int frame_bits_worst_case(const Frame& f) noexcept {
    const int stuffed_region = (f.is_extended() ? 54 : 34) + 8 * payload_bytes(f);
    return frame_bits_unstuffed(f) + (stuffed_region - 1) / 4;
}

int frame_bits_exact(const Frame& f) noexcept {
    std::uint8_t bits[176];
    int n = header_and_data_bits(f, bits);
    const std::uint16_t crc = frame_crc15(f);
    for (int i = 14; i >= 0; --i) bits[n++] = static_cast<std::uint8_t>((crc >> i) & 1U);
    // A stuff bit follows five equal bits and itself starts the next run.
    int stuff = 0, run = 0;
    std::uint8_t last = 2;
    for (int i = 0; i < n; ++i) {
        if (bits[i] == last) {
            ++run;
        } else {
            last = bits[i];
            run = 1;
        }
        if (run == 5) {
            ++stuff;
            last = static_cast<std::uint8_t>(1U - last);
            run = 1;
        }
    }
    return frame_bits_unstuffed(f) + stuff;
}

}  // namespace teleop::can
