#include "drivers/falcon/ftdi.hpp"

#include <cstring>

namespace teleop::falcon::ftdi {

double baud_from_divisor(std::uint16_t value, std::uint16_t index) noexcept {
    // Sub-integer fraction codes of the FT232BM/R (also used by Linux ftdi_sio).
    static constexpr double kFraction[8] = {0.0, 0.5, 0.25, 0.125, 0.375, 0.625, 0.75, 0.875};
    const unsigned code = ((value >> 14) & 0x3u) | ((index & 0x1u) << 2);
    const unsigned integer = value & 0x3FFFu;
    if (integer == 0 && code == 0) return 3'000'000.0;
    if (integer == 1 && code == 0) return 2'000'000.0;
    return 3'000'000.0 / (integer + kFraction[code]);
}

usb::Status Ftdi::control(std::uint8_t request, std::uint16_t value, rt::Nanos deadline) noexcept {
    return dev_.control_out(usb::kRequestTypeVendorOut, request, value, 0, deadline);
}

usb::Status Ftdi::purge(rt::Nanos deadline) noexcept {
    usb::Status s = control(kReset, kPurgeRx, deadline);
    if (s == usb::Status::ok) s = control(kReset, kPurgeTx, deadline);
    return s;
}

usb::Status Ftdi::set_latency_ms(std::uint8_t ms, rt::Nanos deadline) noexcept {
    return control(kSetLatencyTimer, ms, deadline);
}

usb::Status Ftdi::set_baud_divisor(std::uint16_t divisor, rt::Nanos deadline) noexcept {
    return control(kSetBaudRate, divisor, deadline);
}

namespace {

// One vendor request of a mode change, named for the error message.
struct Op {
    std::uint8_t request;
    std::uint16_t value;
    const char* name;
};

// Runs a mode change's requests in order; `step` names the one that failed.
template <std::size_t N>
usb::Status run(Ftdi& chip, const Op (&ops)[N], rt::Nanos deadline, const char*& step) noexcept {
    for (const Op& op : ops) {
        step = op.name;
        const usb::Status s = chip.control(op.request, op.value, deadline);
        if (s != usb::Status::ok) return s;
    }
    return usb::Status::ok;
}

}  // namespace

usb::Status Ftdi::enter_boot_mode(rt::Nanos deadline, const char*& step) noexcept {
    // 16 ms latency: "otherwise firmware checks tend to always fail" (libnifalcon).
    static constexpr Op kOps[] = {
        {kReset, kPurgeRx, "purge RX"},
        {kReset, kPurgeTx, "purge TX"},
        {kSetLatencyTimer, 16, "latency timer 16 ms"},
        {kSetBaudRate, kDivisor9600, "baud 9600 (divisor 0x4138)"},
        {kSetData, kData8N1, "data format 8N1"},
        {kSetFlowCtrl, 0, "flow control off"},
        {kModemCtrl, rts(false), "RTS low"},
        {kModemCtrl, dtr(false), "DTR low"},
        {kModemCtrl, dtr(true), "DTR high"},
    };
    return run(*this, kOps, deadline, step);
}

usb::Status Ftdi::enter_normal_mode(rt::Nanos deadline, const char*& step) noexcept {
    // 1 ms latency: with the default 16 ms the chip holds replies back ("massive slowness").
    static constexpr Op kOps[] = {
        {kSetLatencyTimer, 1, "latency timer 1 ms"},
        {kSetBaudRate, kDivisorNormal, "baud 1.5 Mbaud (divisor 0x0002)"},
        {kReset, kPurgeRx, "purge RX"},
        {kReset, kPurgeTx, "purge TX"},
    };
    return run(*this, kOps, deadline, step);
}

usb::Status Ftdi::write(const std::uint8_t* data, std::size_t n, rt::Nanos deadline) noexcept {
    std::size_t done = 0;
    while (done < n) {
        std::size_t sent = 0;
        const usb::Status s = dev_.bulk_out(kEndpointOut, data + done, n - done, sent, deadline);
        done += sent;
        counters_.bytes_out += sent;
        if (s != usb::Status::ok) return s;
        if (sent == 0) return usb::Status::io_error;  // a zero-length accept would loop forever
    }
    return usb::Status::ok;
}

usb::Status Ftdi::read_packet(std::uint8_t* out, std::size_t capacity, std::size_t& got,
                              rt::Nanos deadline) noexcept {
    got = 0;
    if (out == nullptr || capacity < kPayloadPerPacket) return usb::Status::invalid_argument;
    std::size_t n = 0;
    const usb::Status s = dev_.bulk_in(kEndpointIn, packet_, kPacketSize, n, deadline);
    if (s != usb::Status::ok) return s;
    ++counters_.in_packets;
    if (n < kStatusBytes) {
        ++counters_.short_packets;
        return usb::Status::ok;
    }
    modem_ = packet_[0];
    line_ = packet_[1];
    if ((line_ & kLineErrors) != 0) ++counters_.line_errors;
    got = n - kStatusBytes;
    if (got == 0) ++counters_.status_only_packets;
    std::memcpy(out, packet_ + kStatusBytes, got);  // separate buffers: no overlap (§10)
    counters_.bytes_in += got;
    return usb::Status::ok;
}

}  // namespace teleop::falcon::ftdi
