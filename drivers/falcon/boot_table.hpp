// Validation of the user's firmware file as a TI C28x 8-bit boot table (SPRU095C §4.4, fact
// sheet §2) before a single byte of it goes to the device: key 0x08AA, 8 reserved words, a 22-bit
// entry point, blocks of (size, 22-bit address, data), a zero-size terminator that ends the file.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace teleop::falcon {

struct BootTableInfo {
    std::uint32_t entry_point = 0;
    int blocks = 0;
    std::size_t data_words = 0;
};

// Empty string when valid, else what is wrong and where (byte offsets).
std::string validate_boot_table(const std::uint8_t* data, std::size_t size, BootTableInfo& info);

// Reads and validates `path`; the message names the file.
std::string load_boot_table(const std::string& path, std::vector<std::uint8_t>& out,
                            BootTableInfo& info);

}  // namespace teleop::falcon
