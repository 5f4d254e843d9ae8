// The Falcon driver against a fuzz-driven USB device (libusb's fuzz_mock_backend pattern): fuzz
// bytes choose every transfer's completion status, how long it takes, and what an IN transfer
// carries: the echo of what the host sent (faithful or with one byte changed, so the firmware
// loader's echo check is reached), the boot stage's handshake answer and autobaud 'A', a valid
// reply frame (whole, or cut at any byte), status-only packets, raw bytes, unplug. The driver
// runs its whole start-up (probe, boot mode, handshake, autobaud, download of a small synthetic
// boot table, normal mode, verify) and then 1 kHz ticks with fuzzed force requests (NaN, huge).
// Asserted at the device boundary: every 16-byte command the device receives in normal mode is a
// well-formed frame, and none carries motor current before the driver saw all axes homed;
// the driver's sample stays finite.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <string>

#include "drivers/falcon/falcon_driver.hpp"
#include "drivers/usb/emulated_device.hpp"
#include "tests/drivers/falcon/synthetic_firmware.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace teleop;
using namespace teleop::falcon;

namespace {

class FuzzFunction final : public usb::EmulatedFunction {
public:
    explicit FuzzFunction(FuzzedDataProvider& in) : in_(in) {}
    rt::Nanos now() const noexcept override { return now_; }
    bool attached() const noexcept override { return attached_; }
    void advance(rt::Nanos d) noexcept { now_ += d; }

    usb::Status on_control_out(std::uint8_t, std::uint8_t request, std::uint16_t value,
                               std::uint16_t) noexcept override {
        const usb::Status s = status();
        if (s == usb::Status::ok && request == ftdi::kSetBaudRate) normal_ = value == ftdi::kDivisorNormal;
        if (s == usb::Status::ok && request == ftdi::kReset) echo_.clear();
        return s;
    }
    usb::Status on_bulk_out(std::uint8_t, const std::uint8_t* data, std::size_t n,
                            rt::Nanos deadline) noexcept override {
        const usb::Status s = status();
        if (s == usb::Status::timeout) now_ = deadline;
        if (s != usb::Status::ok) return s;
        for (std::size_t i = 0; i < n; ++i) echo_.push_back(data[i]);
        while (echo_.size() > 4096) echo_.pop_front();
        if (normal_ && n == kFrameSize) on_command(data);
        return s;
    }
    usb::Status on_bulk_in(std::uint8_t, std::uint8_t* data, std::size_t capacity, std::size_t& got,
                           rt::Nanos deadline) noexcept override {
        got = 0;
        if (!alive()) return usb::Status::disconnected;
        now_ += in_.ConsumeIntegralInRange<rt::Nanos>(1, 2000) * rt::kMicrosecond / 4;
        const std::size_t room = capacity < ftdi::kPacketSize ? capacity : ftdi::kPacketSize;
        data[0] = 0x31;  // modem status as an FT232R sends it
        data[1] = in_.ConsumeIntegralInRange<int>(0, 7) == 0 ? in_.ConsumeIntegral<std::uint8_t>() : 0x60;
        std::size_t n = 2;
        auto put = [&](std::uint8_t b) { if (n < room) data[n++] = b; };
        int op = in_.ConsumeIntegralInRange<int>(0, 9);
        // In the boot stage with bytes to echo, mostly echo: a download needs several echoed
        // packets per 62-byte chunk in a row, which uniform choices would almost never give.
        if (!normal_ && !echo_.empty() && (op == 5 || op == 6 || op == 7)) op = 0;
        switch (op) {
            case 0: case 1: {  // echo what the host sent, as the boot stage does
                const std::size_t k = in_.ConsumeIntegralInRange<std::size_t>(1, ftdi::kPayloadPerPacket);
                for (std::size_t i = 0; i < k && !echo_.empty(); ++i) { put(echo_.front()); echo_.pop_front(); }
                break;
            }
            case 2: {  // an echo with one byte changed
                const std::size_t k = in_.ConsumeIntegralInRange<std::size_t>(1, ftdi::kPayloadPerPacket);
                for (std::size_t i = 0; i < k && !echo_.empty(); ++i) { put(echo_.front()); echo_.pop_front(); }
                if (n > 2) data[2 + in_.ConsumeIntegralInRange<std::size_t>(0, n - 3)] ^= in_.ConsumeIntegralInRange<std::uint8_t>(1, 255);
                break;
            }
            case 3: for (std::uint8_t b : {0x0A, 0x44, 0x2C, 0x0D}) put(b); echo_.clear(); break;  // "\nD,\r"
            case 4: put(0x41); echo_.clear(); break;                                                // autobaud
            case 5: case 6: {  // a reply frame, cut after a fuzzed number of bytes
                Reply r;
                for (auto& e : r.encoder) e = in_.ConsumeIntegral<std::int16_t>();
                r.buttons = in_.ConsumeIntegral<std::uint8_t>() & 0x0F;
                r.homed = in_.ConsumeIntegral<std::uint8_t>() & kAllHomed;
                Frame f;
                encode_reply(r, f);
                const std::size_t cut = in_.ConsumeIntegralInRange<std::size_t>(1, 2 * kFrameSize);
                for (std::size_t i = 0; i < cut; ++i) put(f[i % kFrameSize]);
                echo_.clear();
                break;
            }
            case 7: {  // raw bytes
                const std::size_t k = in_.ConsumeIntegralInRange<std::size_t>(0, room);
                for (std::size_t i = 0; i < k; ++i) put(in_.ConsumeIntegral<std::uint8_t>());
                break;
            }
            case 8: now_ = deadline; return usb::Status::timeout;
            default: {
                const usb::Status s = status();
                if (s == usb::Status::timeout) { now_ = deadline; return s; }
                if (s != usb::Status::ok) return s;
                break;  // status-only packet
            }
        }
        if (in_.ConsumeIntegralInRange<int>(0, 15) == 0) n = in_.ConsumeIntegralInRange<std::size_t>(0, 1);  // short
        got = n;
        return usb::Status::ok;
    }

    bool driver_saw_homed = false;  // set by the harness from the driver's sample

private:
    bool alive() noexcept {
        if (in_.remaining_bytes() == 0) attached_ = false;  // the input is used up: unplug
        return attached_;
    }
    usb::Status status() noexcept {
        if (!alive()) return usb::Status::disconnected;
        now_ += rt::kMicrosecond;
        switch (in_.ConsumeIntegralInRange<int>(0, 31)) {
            case 0: return usb::Status::timeout;
            case 1: return usb::Status::stall;
            case 2: return usb::Status::io_error;
            case 3: return usb::Status::overflow;
            case 4: attached_ = false; return usb::Status::disconnected;
            default: return usb::Status::ok;
        }
    }
    void on_command(const std::uint8_t* frame) noexcept {
        Command c;
        FUZZ_REQUIRE(decode_command(frame, c) == FrameError::none);
        if (!driver_saw_homed) FUZZ_REQUIRE(c.motor[0] == 0 && c.motor[1] == 0 && c.motor[2] == 0);
    }

    FuzzedDataProvider& in_;
    rt::Nanos now_ = 1'000'000'000;
    bool attached_ = true;
    bool normal_ = false;
    std::deque<std::uint8_t> echo_;
};

std::string g_firmware;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    g_firmware = falcon::testing::write_temp(falcon::testing::synthetic_boot_table({40, 25}, 3));
    return g_firmware.empty() ? 1 : 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    FuzzedDataProvider in(data, size);
    FuzzFunction fn(in);
    usb::EmulatedOpener opener(fn);
    FalconConfig cfg;
    cfg.loader.firmware_path = g_firmware;
    cfg.loader.always_load = in.ConsumeBool();
    cfg.loader.attempts = 2;
    cfg.loader.handshake_tries = 3;
    cfg.loader.probe_rounds = 2;
    FalconDriver driver(opener, cfg);
    const std::string err = driver.start();
    if (std::getenv("FUZZ_VERBOSE")) std::fprintf(stderr, "start: %s\n", err.empty() ? "ok" : err.c_str());
    if (!err.empty()) return 0;  // a specific message; the loader gave up cleanly
    for (int tick = 0; tick < 200 && fn.attached(); ++tick) {
        fn.advance(rt::kMillisecond);
        if (in.ConsumeBool()) {
            Vec3 f{in.ConsumeFloatingPoint<double>(), in.ConsumeFloatingPoint<double>(),
                   in.ConsumeFloatingPoint<double>()};
            if (in.ConsumeIntegralInRange<int>(0, 7) == 0) f.x() = std::nan("");
            driver.set_force(f);
        }
        driver.step(fn.now());
        const FalconSample& s = driver.sample();
        fn.driver_saw_homed = fn.driver_saw_homed || s.homed;
        FUZZ_REQUIRE(std::isfinite(s.position.x()) && std::isfinite(s.position.y()) && std::isfinite(s.position.z()));
        FUZZ_REQUIRE(std::isfinite(s.velocity.norm()));
    }
    driver.stop();
    return 0;
}
