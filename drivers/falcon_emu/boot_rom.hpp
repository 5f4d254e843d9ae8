// The DSP side before firmware runs (fact sheet §2): after a DTR low→high edge the boot stage
// answers "\nC\r" at 9600 baud with "\nD,\r"; then 'A' locks the TI SCI autobaud and is echoed;
// from there every byte is echoed while an 8-bit TI boot table (key 0x08AA, 8 reserved words,
// entry point, blocks, zero terminator) streams in. When the terminator arrives the firmware
// starts. The DTR/handshake meaning is undocumented; this is our model of it.
#pragma once

#include <cstddef>
#include <cstdint>

namespace teleop::falcon_emu {

enum class BootState : std::uint8_t { idle, wait_handshake, wait_autobaud, download, booted, rejected };
const char* to_string(BootState s) noexcept;

struct BootFaults {
    int ignore_handshakes = 0;   // the next N complete "\nC\r" get no answer
    int handshake_junk = 0;      // bytes of junk sent before the next handshake answer (no-hub case)
    bool mute = false;           // the boot stage never answers anything
    long corrupt_echo_at = -1;   // download byte index whose echo is wrong (bit 0 flipped)
    long drop_echo_at = -1;      // download byte index whose echo is lost
    int echo_fault_downloads = 1;  // downloads the echo faults apply to before they clear
};

class BootRom {
public:
    // Output sink: bytes the DSP sends back to the host.
    using Sink = void (*)(void* ctx, const std::uint8_t* data, std::size_t n);
    void set_sink(Sink sink, void* ctx) noexcept { sink_ = sink; ctx_ = ctx; }

    void reset() noexcept;  // DTR edge / power: back to waiting for the handshake
    void power_off() noexcept { state_ = BootState::idle; }
    void set_booted() noexcept { state_ = BootState::booted; }  // start with firmware already loaded
    // One byte from the host at the given divisor.
    void receive(std::uint8_t byte, std::uint16_t divisor) noexcept;

    BootState state() const noexcept { return state_; }
    BootFaults& faults() noexcept { return faults_; }
    std::uint32_t entry_point() const noexcept { return entry_; }
    int blocks() const noexcept { return blocks_; }
    long words() const noexcept { return words_; }
    long download_bytes() const noexcept { return index_; }
    int downloads_started() const noexcept { return downloads_; }
    int handshakes_answered() const noexcept { return handshakes_; }

private:
    void send(const std::uint8_t* d, std::size_t n) noexcept;
    void download_byte(std::uint8_t b) noexcept;
    void parse(std::uint8_t b) noexcept;

    Sink sink_ = nullptr;
    void* ctx_ = nullptr;
    BootFaults faults_;
    BootState state_ = BootState::idle;
    std::uint8_t hs_[3] = {};
    std::size_t hs_len_ = 0;
    std::uint16_t locked_divisor_ = 0;
    int downloads_ = 0, handshakes_ = 0;
    bool echo_fault_active_ = false;
    long index_ = 0;
    // boot table parser
    enum class Part : std::uint8_t { key, reserved, entry, size, address, data };
    Part part_ = Part::key;
    std::uint8_t lo_ = 0;
    bool have_lo_ = false;
    int field_words_ = 0;
    std::uint32_t entry_ = 0, block_left_ = 0;
    int blocks_ = 0;
    long words_ = 0;
};

}  // namespace teleop::falcon_emu
