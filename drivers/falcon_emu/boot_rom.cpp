#include "drivers/falcon_emu/boot_rom.hpp"

#include "drivers/falcon/ftdi.hpp"

namespace teleop::falcon_emu {

const char* to_string(BootState s) noexcept {
    switch (s) {
        case BootState::idle: return "idle";
        case BootState::wait_handshake: return "waiting for handshake";
        case BootState::wait_autobaud: return "waiting for autobaud 'A'";
        case BootState::download: return "downloading";
        case BootState::booted: return "firmware running";
        case BootState::rejected: return "boot table rejected";
    }
    return "?";
}

void BootRom::reset() noexcept {
    state_ = BootState::wait_handshake;
    hs_len_ = 0;
}

void BootRom::send(const std::uint8_t* d, std::size_t n) noexcept {
    if (sink_ != nullptr && !faults_.mute) sink_(ctx_, d, n);
}

void BootRom::receive(std::uint8_t byte, std::uint16_t divisor) noexcept {
    switch (state_) {
        case BootState::idle:
        case BootState::booted:
        case BootState::rejected: return;
        case BootState::wait_handshake: {
            if (divisor != falcon::ftdi::kDivisor9600) return;  // garbled at the wrong rate
            if (hs_len_ == 3) {
                hs_[0] = hs_[1];
                hs_[1] = hs_[2];
                hs_len_ = 2;
            }
            hs_[hs_len_++] = byte;
            if (hs_len_ == 3 && hs_[0] == 0x0A && hs_[1] == 0x43 && hs_[2] == 0x0D) {
                hs_len_ = 0;
                if (faults_.ignore_handshakes > 0) {
                    --faults_.ignore_handshakes;
                    return;
                }
                static constexpr std::uint8_t kReply[4] = {0x0A, 0x44, 0x2C, 0x0D};  // "\nD,\r"
                for (; faults_.handshake_junk > 0; --faults_.handshake_junk) {
                    const std::uint8_t junk = static_cast<std::uint8_t>(faults_.handshake_junk * 37);
                    send(&junk, 1);
                }
                send(kReply, sizeof kReply);
                if (!faults_.mute) {
                    ++handshakes_;
                    state_ = BootState::wait_autobaud;
                }
            }
            return;
        }
        case BootState::wait_autobaud:
            // SCI autobaud locks on 'A' at whatever rate the host now uses.
            if (byte != 0x41 || divisor == falcon::ftdi::kDivisor9600) return;
            locked_divisor_ = divisor;
            send(&byte, 1);
            if (faults_.mute) return;
            state_ = BootState::download;
            ++downloads_;
            echo_fault_active_ = faults_.echo_fault_downloads > 0;
            if (echo_fault_active_) --faults_.echo_fault_downloads;
            index_ = 0;
            part_ = Part::key;
            have_lo_ = false;
            field_words_ = 0;
            blocks_ = 0;
            words_ = 0;
            return;
        case BootState::download:
            if (divisor != locked_divisor_) return;  // lost sync: no echo
            download_byte(byte);
            return;
    }
}

void BootRom::download_byte(std::uint8_t b) noexcept {
    std::uint8_t echo = b;
    bool drop = false;
    if (echo_fault_active_) {
        if (index_ == faults_.corrupt_echo_at) echo = static_cast<std::uint8_t>(b ^ 0x01);
        if (index_ == faults_.drop_echo_at) drop = true;
    }
    ++index_;
    if (!drop) send(&echo, 1);
    parse(b);
}

// 8-bit boot table: 16-bit words LSB first. Key, 8 reserved, entry (MSW, LSW), then blocks of
// (size, address MSW, address LSW, data...) until a size of zero.
void BootRom::parse(std::uint8_t b) noexcept {
    if (!have_lo_) {
        lo_ = b;
        have_lo_ = true;
        return;
    }
    have_lo_ = false;
    const std::uint16_t w = static_cast<std::uint16_t>(lo_ | (b << 8));
    switch (part_) {
        case Part::key:
            if (w != 0x08AA) {
                state_ = BootState::rejected;
                return;
            }
            part_ = Part::reserved;
            field_words_ = 0;
            return;
        case Part::reserved:
            if (++field_words_ == 8) {
                part_ = Part::entry;
                field_words_ = 0;
            }
            return;
        case Part::entry:
            entry_ = field_words_ == 0 ? static_cast<std::uint32_t>(w) << 16 : (entry_ | w);
            if (++field_words_ == 2) part_ = Part::size;
            return;
        case Part::size:
            if (w == 0) {
                state_ = BootState::booted;
                return;
            }
            block_left_ = w;
            part_ = Part::address;
            field_words_ = 0;
            return;
        case Part::address:
            if (++field_words_ == 2) part_ = Part::data;
            return;
        case Part::data:
            ++words_;
            if (--block_left_ == 0) {
                ++blocks_;
                part_ = Part::size;
            }
            return;
    }
}

}  // namespace teleop::falcon_emu
