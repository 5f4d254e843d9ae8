// A synthetic TI 8-bit boot table for tests (the project ships no Novint firmware): the layout
// of nvent_firmware.bin (key 0x08AA, 8 reserved words, entry 0x3F8002, data blocks, zero
// terminator) filled with seeded pseudo-random words. Written to a temp file; never committed.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unistd.h>
#include <vector>

namespace teleop::falcon::testing {

inline void put_word(std::vector<std::uint8_t>& v, std::uint16_t w) {
    v.push_back(static_cast<std::uint8_t>(w & 0xFF));
    v.push_back(static_cast<std::uint8_t>(w >> 8));
}

// Default sizes give 8 474 bytes, close to the 8 492-byte nVent image.
inline std::vector<std::uint8_t> synthetic_boot_table(std::vector<std::uint16_t> block_words = {2000, 1500, 700},
                                                      std::uint32_t seed = 7) {
    std::vector<std::uint8_t> v;
    put_word(v, 0x08AA);
    for (int i = 0; i < 8; ++i) put_word(v, 0);
    put_word(v, 0x003F);  // entry point 0x3F8002, MSW first
    put_word(v, 0x8002);
    std::uint32_t x = seed;
    std::uint32_t addr = 0x3F8000;
    for (std::uint16_t n : block_words) {
        put_word(v, n);
        put_word(v, static_cast<std::uint16_t>(addr >> 16));
        put_word(v, static_cast<std::uint16_t>(addr & 0xFFFF));
        for (std::uint16_t i = 0; i < n; ++i) {
            x = x * 1103515245u + 12345u;
            put_word(v, static_cast<std::uint16_t>(x >> 16));
        }
        addr += n;
    }
    put_word(v, 0);  // terminator
    return v;
}

// Writes bytes to a fresh temp file; the caller removes it with unlink().
inline std::string write_temp(const std::vector<std::uint8_t>& bytes) {
    char path[] = "/tmp/test_falcon_fw_XXXXXX";
    const int fd = mkstemp(path);
    if (fd < 0) return {};
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = write(fd, bytes.data() + done, bytes.size() - done);
        if (n <= 0) break;
        done += static_cast<std::size_t>(n);
    }
    close(fd);
    return path;
}

struct TempFile {
    std::string path;
    explicit TempFile(const std::vector<std::uint8_t>& bytes) : path(write_temp(bytes)) {}
    ~TempFile() {
        if (!path.empty()) unlink(path.c_str());
    }
    TempFile(const TempFile&) = delete;
    TempFile& operator=(const TempFile&) = delete;
};

}  // namespace teleop::falcon::testing
