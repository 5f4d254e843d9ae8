// Emulated FT232R: the registers the Falcon's host driver writes (baud divisor, latency timer,
// DTR/RTS, data format, flow control) and the device→host FIFO that becomes 64-byte IN packets,
// each led by two status bytes. Break marks let a fault split a reply across packets.
#pragma once

#include <cstddef>
#include <cstdint>

#include "drivers/usb/device.hpp"

namespace teleop::falcon_emu {

struct FtdiRegisters {
    std::uint16_t baud_divisor = 0x4138;  // power-up default of our model: 9600
    std::uint8_t latency_ms = 16;
    bool dtr = false, rts = false;
    std::uint16_t data_format = 0x0008;
    std::uint16_t flow = 0;
};

struct FtdiChipCounters {
    std::uint64_t control_requests = 0;
    std::uint64_t unknown_requests = 0;
    std::uint64_t purges_rx = 0, purges_tx = 0;
    std::uint64_t fifo_overflow_bytes = 0;
};

class FtdiChip {
public:
    static constexpr std::size_t kFifoSize = 4096;

    // Applies one vendor request. Sets `dtr_rose` when DTR went low → high.
    usb::Status control(std::uint8_t request, std::uint16_t value, std::uint16_t index,
                        bool& dtr_rose) noexcept;

    void push(const std::uint8_t* data, std::size_t n) noexcept;
    void mark_break() noexcept;  // the next IN packet ends here
    std::size_t pending() const noexcept { return count_; }
    void clear_tx() noexcept;

    // Fills one IN packet: 2 status bytes + up to 62 data bytes (fewer at a break mark).
    std::size_t take_packet(std::uint8_t* out, std::size_t capacity) noexcept;

    double baud() const noexcept;
    void flag_line_error(std::uint8_t bits) noexcept { line_error_ |= bits; }
    const FtdiRegisters& registers() const noexcept { return regs_; }
    const FtdiChipCounters& counters() const noexcept { return counters_; }
    void reset() noexcept;  // USB re-enumeration / power: registers to defaults, FIFO empty

private:
    FtdiRegisters regs_;
    FtdiChipCounters counters_;
    std::uint8_t fifo_[kFifoSize] = {};
    std::size_t head_ = 0, count_ = 0;
    static constexpr std::size_t kMaxBreaks = 32;
    std::size_t breaks_[kMaxBreaks] = {};  // distance from head at which a packet must end
    std::size_t nbreaks_ = 0;
    std::uint8_t line_error_ = 0;
};

}  // namespace teleop::falcon_emu
