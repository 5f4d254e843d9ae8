#include "drivers/falcon_emu/ftdi_chip.hpp"

#include "drivers/falcon/ftdi.hpp"

namespace teleop::falcon_emu {

namespace ftdi = falcon::ftdi;

usb::Status FtdiChip::control(std::uint8_t request, std::uint16_t value, std::uint16_t index,
                              bool& dtr_rose) noexcept {
    dtr_rose = false;
    ++counters_.control_requests;
    switch (request) {
        case ftdi::kReset:
            if (value == ftdi::kPurgeRx) ++counters_.purges_rx;  // host→device bytes are consumed at once
            else if (value == ftdi::kPurgeTx) {
                ++counters_.purges_tx;
                clear_tx();
            } else if (value == 0) reset();
            else return usb::Status::stall;
            return usb::Status::ok;
        case ftdi::kModemCtrl: {
            const bool was = regs_.dtr;
            if (value & 0x0100) regs_.dtr = (value & 0x01) != 0;
            if (value & 0x0200) regs_.rts = (value & 0x02) != 0;
            dtr_rose = !was && regs_.dtr;
            return usb::Status::ok;
        }
        case ftdi::kSetFlowCtrl: regs_.flow = index; return usb::Status::ok;
        case ftdi::kSetBaudRate:
            if ((value & 0x3FFF) == 0 && (value >> 14) != 0) return usb::Status::stall;
            regs_.baud_divisor = value;
            return usb::Status::ok;
        case ftdi::kSetData: regs_.data_format = value; return usb::Status::ok;
        case ftdi::kSetLatencyTimer:
            if (value == 0 || value > 255) return usb::Status::stall;
            regs_.latency_ms = static_cast<std::uint8_t>(value);
            return usb::Status::ok;
        default: ++counters_.unknown_requests; return usb::Status::stall;
    }
}

double FtdiChip::baud() const noexcept { return ftdi::baud_from_divisor(regs_.baud_divisor); }

void FtdiChip::push(const std::uint8_t* data, std::size_t n) noexcept {
    for (std::size_t i = 0; i < n; ++i) {
        if (count_ == kFifoSize) {
            ++counters_.fifo_overflow_bytes;
            continue;
        }
        fifo_[(head_ + count_) % kFifoSize] = data[i];
        ++count_;
    }
}

void FtdiChip::mark_break() noexcept {
    if (nbreaks_ < kMaxBreaks && count_ > 0 && (nbreaks_ == 0 || breaks_[nbreaks_ - 1] != count_))
        breaks_[nbreaks_++] = count_;
}

void FtdiChip::clear_tx() noexcept {
    head_ = count_ = nbreaks_ = 0;
}

void FtdiChip::reset() noexcept {
    regs_ = FtdiRegisters{};
    clear_tx();
    line_error_ = 0;
}

std::size_t FtdiChip::take_packet(std::uint8_t* out, std::size_t capacity) noexcept {
    if (capacity < ftdi::kStatusBytes) return 0;
    out[0] = 0x01;                                           // modem status (reserved bit set)
    out[1] = static_cast<std::uint8_t>(0x60 | line_error_);  // THRE | TEMT (+ errors)
    line_error_ = 0;
    std::size_t n = capacity - ftdi::kStatusBytes;
    if (n > ftdi::kPayloadPerPacket) n = ftdi::kPayloadPerPacket;
    if (n > count_) n = count_;
    if (nbreaks_ > 0 && breaks_[0] < n) n = breaks_[0];
    for (std::size_t i = 0; i < n; ++i) out[ftdi::kStatusBytes + i] = fifo_[(head_ + i) % kFifoSize];
    head_ = (head_ + n) % kFifoSize;
    count_ -= n;
    // Break marks are distances from the head: shift them, drop the ones consumed.
    std::size_t k = 0;
    for (std::size_t i = 0; i < nbreaks_; ++i)
        if (breaks_[i] > n) breaks_[k++] = breaks_[i] - n;
    nbreaks_ = k;
    return ftdi::kStatusBytes + n;
}

}  // namespace teleop::falcon_emu
