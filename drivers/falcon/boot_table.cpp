#include "drivers/falcon/boot_table.hpp"

#include <cstdio>

namespace teleop::falcon {
namespace {

constexpr std::uint16_t kKey8Bit = 0x08AA;
constexpr std::size_t kMaxImage = 256 * 1024;  // far above the DSP's RAM; a sanity bound
constexpr std::uint32_t kAddressLimit = 1u << 22;

std::string hex(std::uint32_t v, int width) {
    char b[16];
    std::snprintf(b, sizeof b, "0x%0*X", width, v);
    return b;
}

}  // namespace

std::string validate_boot_table(const std::uint8_t* data, std::size_t size, BootTableInfo& info) {
    info = BootTableInfo{};
    if (data == nullptr || size == 0) return "file is empty";
    if (size > kMaxImage)
        return "file is " + std::to_string(size) + " bytes, more than any Falcon firmware (limit " +
               std::to_string(kMaxImage) + ")";
    if (size % 2 != 0) return "odd length (" + std::to_string(size) + " bytes): a boot table is 16-bit words";
    std::size_t off = 0;
    auto word = [&](std::uint16_t& w) {
        if (off + 2 > size) return false;
        w = static_cast<std::uint16_t>(data[off] | (data[off + 1] << 8));  // LSB first
        off += 2;
        return true;
    };
    std::uint16_t w = 0;
    word(w);
    if (w != kKey8Bit)
        return "key word is " + hex(w, 4) + ", expected 0x08AA (8-bit TI boot table): not a Falcon firmware image";
    for (int i = 0; i < 8; ++i)
        if (!word(w)) return "truncated in the 8 reserved words";
    std::uint16_t hi = 0, lo = 0;
    if (!word(hi) || !word(lo)) return "truncated in the entry point";
    info.entry_point = (static_cast<std::uint32_t>(hi) << 16) | lo;
    if (info.entry_point >= kAddressLimit)
        return "entry point " + hex(info.entry_point, 6) + " is beyond the C28x's 22-bit address space";
    for (;;) {
        const std::size_t block_at = off;
        std::uint16_t n = 0;
        if (!word(n))
            return "no terminating zero block: file ends at byte " + std::to_string(size) + " after " +
                   std::to_string(info.blocks) + " blocks";
        if (n == 0) break;
        const std::string where = "block " + std::to_string(info.blocks + 1) + " (byte " + std::to_string(block_at) + ")";
        if (!word(hi) || !word(lo)) return where + ": truncated in its address";
        const std::uint32_t addr = (static_cast<std::uint32_t>(hi) << 16) | lo;
        if (addr >= kAddressLimit || addr + n > kAddressLimit)
            return where + ": " + std::to_string(n) + " words at " + hex(addr, 6) +
                   " run past the 22-bit address space";
        if (off + 2u * n > size)
            return where + ": claims " + std::to_string(n) + " words but only " +
                   std::to_string((size - off) / 2) + " remain";
        off += 2u * n;
        ++info.blocks;
        info.data_words += n;
    }
    if (info.blocks == 0) return "boot table has no data blocks";
    if (off != size)
        return std::to_string(size - off) + " bytes after the terminating block (byte " + std::to_string(off) +
               "): truncated or concatenated file";
    return {};
}

std::string load_boot_table(const std::string& path, std::vector<std::uint8_t>& out,
                            BootTableInfo& info) {
    out.clear();
    if (path.empty())
        return "no firmware file configured: set the Falcon firmware path to your copy of Novint's "
               "nvent_firmware.bin (the project does not ship it)";
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) return "cannot open firmware file '" + path + "' (missing or not readable)";
    std::uint8_t buf[4096];
    std::size_t n = 0;
    bool too_big = false;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) {
        out.insert(out.end(), buf, buf + n);
        if (out.size() > kMaxImage) {
            too_big = true;
            break;
        }
    }
    const bool failed = std::ferror(f) != 0;
    std::fclose(f);
    if (failed) return "error reading firmware file '" + path + "'";
    (void)too_big;  // validate_boot_table reports the size
    const std::string e = validate_boot_table(out.data(), out.size(), info);
    if (!e.empty()) {
        out.clear();
        return "firmware file '" + path + "' is not a valid TI boot table: " + e;
    }
    return {};
}

}  // namespace teleop::falcon
