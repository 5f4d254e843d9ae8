// The Falcon's FT232R as the host sees it (fact sheet §1): vendor control requests for purge,
// modem lines, baud divisor, data format, latency timer; bulk EP 0x02 OUT / 0x81 IN with 64-byte
// packets, every IN packet led by two status bytes (modem, line) that are stripped here. A packet
// with only those two bytes is the chip's normal "nothing to send" answer.
#pragma once

#include <cstddef>
#include <cstdint>

#include "drivers/usb/device.hpp"

namespace teleop::falcon::ftdi {

inline constexpr std::uint16_t kVendorId = 0x0403;
inline constexpr std::uint16_t kProductId = 0xCB48;
inline constexpr std::uint8_t kEndpointOut = 0x02;
inline constexpr std::uint8_t kEndpointIn = 0x81;
inline constexpr std::size_t kPacketSize = 64;
inline constexpr std::size_t kStatusBytes = 2;
inline constexpr std::size_t kPayloadPerPacket = kPacketSize - kStatusBytes;

enum Request : std::uint8_t {
    kReset = 0x00,
    kModemCtrl = 0x01,
    kSetFlowCtrl = 0x02,
    kSetBaudRate = 0x03,
    kSetData = 0x04,
    kSetLatencyTimer = 0x09,
};
inline constexpr std::uint16_t kPurgeRx = 1;
inline constexpr std::uint16_t kPurgeTx = 2;
inline constexpr std::uint16_t kData8N1 = 0x0008;

// Baud divisor words (FT232R: 3 MHz / divisor, bits 14-15 a fraction code).
inline constexpr std::uint16_t kDivisor9600 = 0x4138;      // 312.5 → 9600 (handshake)
inline constexpr std::uint16_t kDivisorDownload = 0x0015;  // 21 → 142 857 (firmware download)
inline constexpr std::uint16_t kDivisorNormal = 0x0002;    // 2 → 1.5 Mbaud (run)
double baud_from_divisor(std::uint16_t value, std::uint16_t index = 0) noexcept;

// Modem control word: high byte = which lines to change, low byte = levels.
constexpr std::uint16_t dtr(bool high) { return static_cast<std::uint16_t>(0x0100 | (high ? 0x01 : 0)); }
constexpr std::uint16_t rts(bool high) { return static_cast<std::uint16_t>(0x0200 | (high ? 0x02 : 0)); }

// Line status error bits in the second status byte.
inline constexpr std::uint8_t kLineErrors = 0x1E;  // overrun, parity, framing, break

struct FtdiCounters {
    std::uint64_t in_packets = 0;
    std::uint64_t status_only_packets = 0;
    std::uint64_t short_packets = 0;  // fewer than 2 bytes: not an FTDI packet
    std::uint64_t line_errors = 0;    // packets whose line status flagged an error
    std::uint64_t bytes_in = 0;
    std::uint64_t bytes_out = 0;
};

class Ftdi {
public:
    explicit Ftdi(usb::Device& dev) noexcept : dev_(dev) {}

    usb::Device& device() noexcept { return dev_; }
    usb::Status control(std::uint8_t request, std::uint16_t value, rt::Nanos deadline) noexcept;
    usb::Status purge(rt::Nanos deadline) noexcept;  // RX then TX
    usb::Status set_latency_ms(std::uint8_t ms, rt::Nanos deadline) noexcept;
    usb::Status set_baud_divisor(std::uint16_t divisor, rt::Nanos deadline) noexcept;

    // Start-up sequences; on failure `step` names the request that failed.
    usb::Status enter_boot_mode(rt::Nanos deadline, const char*& step) noexcept;  // §2 steps 1-4
    usb::Status enter_normal_mode(rt::Nanos deadline, const char*& step) noexcept;  // §1

    usb::Status write(const std::uint8_t* data, std::size_t n, rt::Nanos deadline) noexcept;

    // One IN transfer; its payload (status bytes stripped) goes to `out` (capacity ≥ 62).
    usb::Status read_packet(std::uint8_t* out, std::size_t capacity, std::size_t& got,
                            rt::Nanos deadline) noexcept;

    std::uint8_t modem_status() const noexcept { return modem_; }
    std::uint8_t line_status() const noexcept { return line_; }
    const FtdiCounters& counters() const noexcept { return counters_; }

private:
    usb::Device& dev_;
    std::uint8_t packet_[kPacketSize] = {};
    std::uint8_t modem_ = 0, line_ = 0;
    FtdiCounters counters_;
};

}  // namespace teleop::falcon::ftdi
