#include "drivers/falcon/firmware_loader.hpp"

#include <cstdio>
#include <cstring>

#include "drivers/falcon/codec.hpp"
#include "drivers/falcon/frame_buffer.hpp"

namespace teleop::falcon {

const char* to_string(LoadStep s) noexcept {
    switch (s) {
        case LoadStep::validate: return "validate firmware file";
        case LoadStep::open: return "open device";
        case LoadStep::probe: return "probe for running firmware";
        case LoadStep::boot_mode: return "enter boot mode";
        case LoadStep::handshake: return "handshake";
        case LoadStep::autobaud: return "autobaud";
        case LoadStep::download: return "download";
        case LoadStep::normal_mode: return "enter normal mode";
        case LoadStep::verify: return "verify firmware runs";
        case LoadStep::done: return "done";
        case LoadStep::failed: return "failed";
    }
    return "?";
}

bool probe_firmware(ftdi::Ftdi& f, int rounds, rt::Nanos per_round) {
    Frame cmd;
    encode_command(Command{}, cmd);  // zero force, no homing, LEDs off
    FrameBuffer rx;
    std::uint8_t buf[ftdi::kPayloadPerPacket];
    for (int r = 0; r < rounds; ++r) {
        usb::Device& d = f.device();
        const rt::Nanos until = d.now() + per_round;
        if (f.write(cmd.data(), cmd.size(), until) != usb::Status::ok) return false;
        while (d.now() < until) {
            std::size_t got = 0;
            const usb::Status s = f.read_packet(buf, sizeof buf, got, until);
            if (s == usb::Status::timeout) break;
            if (s != usb::Status::ok) return false;
            rx.push(buf, got);
            Frame fr;
            if (rx.pop(fr)) return true;
        }
    }
    return false;
}

FirmwareLoader::FirmwareLoader(usb::Opener& opener, LoaderConfig cfg)
    : opener_(opener), cfg_(std::move(cfg)) {}

std::string FirmwareLoader::usb_failure(const char* what, usb::Status s) const {
    std::string m = std::string(what) + ": " + usb::to_string(s);
    if (dev_ && dev_->last_error()[0] != '\0') m += std::string(" (") + dev_->last_error() + ")";
    if (s == usb::Status::disconnected) m += "; check the cable and the Falcon's power supply";
    return m;
}

LoadReport FirmwareLoader::run(std::unique_ptr<usb::Device>& device) {
    state_ = LoadStep::validate;
    report_ = LoadReport{};
    while (state_ != LoadStep::done && state_ != LoadStep::failed) {
        switch (state_) {
            case LoadStep::validate: state_ = do_validate(); break;
            case LoadStep::open: state_ = do_open(); break;
            case LoadStep::probe: state_ = do_probe(); break;
            case LoadStep::boot_mode: state_ = do_boot_mode(); break;
            case LoadStep::handshake: state_ = do_handshake(); break;
            case LoadStep::autobaud: state_ = do_autobaud(); break;
            case LoadStep::download: state_ = do_download(); break;
            case LoadStep::normal_mode: state_ = do_normal_mode(); break;
            case LoadStep::verify: state_ = do_verify(); break;
            case LoadStep::done:
            case LoadStep::failed: break;
        }
    }
    report_.ok = state_ == LoadStep::done;
    ftdi_.reset();
    if (report_.ok) device = std::move(dev_);
    dev_.reset();
    return report_;
}

LoadStep FirmwareLoader::do_validate() {
    if (!cfg_.firmware_path.empty()) {
        const std::string e = load_boot_table(cfg_.firmware_path, image_, report_.image);
        if (!e.empty()) {
            report_.failed_step = LoadStep::validate;
            report_.message = e;
            return LoadStep::failed;
        }
    }
    return LoadStep::open;
}

LoadStep FirmwareLoader::do_open() {
    ftdi_.reset();
    dev_.reset();  // close before re-opening
    std::string err;
    dev_ = opener_.open(err);
    if (!dev_) {
        report_.failed_step = LoadStep::open;
        report_.message = "cannot open the Falcon: " + err;
        return LoadStep::failed;
    }
    ftdi_ = std::make_unique<ftdi::Ftdi>(*dev_);
    if (!probed_ && !cfg_.always_load) return LoadStep::probe;
    return LoadStep::boot_mode;
}

LoadStep FirmwareLoader::do_probe() {
    probed_ = true;
    const char* step = "";
    const usb::Status s = ftdi_->enter_normal_mode(deadline(cfg_.control_timeout), step);
    if (s != usb::Status::ok) {
        report_.failed_step = LoadStep::probe;
        report_.message = usb_failure((std::string("probe: FTDI ") + step).c_str(), s);
        return LoadStep::failed;
    }
    if (probe_firmware(*ftdi_, cfg_.probe_rounds, cfg_.probe_timeout)) return LoadStep::done;
    if (!dev_->connected()) {
        report_.failed_step = LoadStep::probe;
        report_.message = usb_failure("probe", usb::Status::disconnected);
        return LoadStep::failed;
    }
    if (image_.empty()) {
        report_.failed_step = LoadStep::probe;
        report_.message =
            "the Falcon's firmware is not running and no firmware file is configured: set the firmware "
            "path to your copy of Novint's nvent_firmware.bin (not shipped with this project)";
        return LoadStep::failed;
    }
    return LoadStep::boot_mode;
}

LoadStep FirmwareLoader::attempt_failed(std::string why) {
    report_.failed_step = state_;
    report_.message = "firmware load attempt " + std::to_string(report_.attempts) + " of " +
                      std::to_string(cfg_.attempts) + " failed at " + to_string(state_) + ": " + why;
    if (report_.attempts >= cfg_.attempts) return LoadStep::failed;
    report_.chunk = report_.byte = -1;
    return LoadStep::open;  // close and re-open, then boot mode again
}

LoadStep FirmwareLoader::do_boot_mode() {
    ++report_.attempts;
    report_.downloaded = false;
    const char* step = "";
    const usb::Status s = ftdi_->enter_boot_mode(deadline(cfg_.control_timeout), step);
    if (s != usb::Status::ok) return attempt_failed(usb_failure((std::string("FTDI ") + step).c_str(), s));
    return LoadStep::handshake;
}

LoadStep FirmwareLoader::do_handshake() {
    static constexpr std::uint8_t kHello[3] = {0x0A, 0x43, 0x0D};  // "\nC\r"
    static constexpr std::uint8_t kReply[4] = {0x0A, 0x44, 0x2C, 0x0D};  // "\nD,\r"
    // A sliding window: the last 3 bytes of what came before, then the newest packet, so a
    // reply split across packets or preceded by any amount of junk is still found.
    std::uint8_t seen[3 + ftdi::kPayloadPerPacket];
    for (int t = 1; t <= cfg_.handshake_tries; ++t) {
        const rt::Nanos until = deadline(cfg_.handshake_timeout);
        usb::Status s = ftdi_->write(kHello, sizeof kHello, until);
        if (s != usb::Status::ok) return attempt_failed(usb_failure("writing \"\\nC\\r\"", s));
        std::size_t keep = 0;
        while (dev_->now() < until) {
            std::size_t got = 0;
            s = ftdi_->read_packet(seen + keep, sizeof seen - keep, got, until);
            if (s == usb::Status::timeout) break;
            if (s != usb::Status::ok) return attempt_failed(usb_failure("reading the handshake reply", s));
            const std::size_t n = keep + got;
            // Accept the reply anywhere: hosts have seen a leading 0x00 or junk before it.
            for (std::size_t i = 0; i + sizeof kReply <= n; ++i)
                if (std::memcmp(seen + i, kReply, sizeof kReply) == 0) return LoadStep::autobaud;
            keep = n < 3 ? n : 3;
            std::memmove(seen, seen + n - keep, keep);
        }
    }
    return attempt_failed("no \"\\nD,\\r\" answer to \"\\nC\\r\" at 9600 baud in " +
                          std::to_string(cfg_.handshake_tries) +
                          " tries; the DSP is not in its boot stage (is the Falcon's power supply on?)");
}

LoadStep FirmwareLoader::do_autobaud() {
    const char* step = "DTR low";
    const rt::Nanos until = deadline(cfg_.autobaud_timeout);
    usb::Status s = ftdi_->control(ftdi::kModemCtrl, ftdi::dtr(false), until);
    if (s == usb::Status::ok) {
        step = "baud ≈142.9 kbaud (divisor 0x0015)";
        s = ftdi_->set_baud_divisor(ftdi::kDivisorDownload, until);
    }
    if (s != usb::Status::ok) return attempt_failed(usb_failure((std::string("FTDI ") + step).c_str(), s));
    const std::uint8_t a = 0x41;
    s = ftdi_->write(&a, 1, until);
    if (s != usb::Status::ok) return attempt_failed(usb_failure("writing 'A'", s));
    std::uint8_t buf[ftdi::kPayloadPerPacket];
    std::size_t total = 0;
    std::uint8_t last = 0;
    while (dev_->now() < until) {
        std::size_t got = 0;
        s = ftdi_->read_packet(buf, sizeof buf, got, until);
        if (s == usb::Status::timeout) break;
        if (s != usb::Status::ok) return attempt_failed(usb_failure("reading the autobaud echo", s));
        if (got == 0) continue;
        total += got;
        last = buf[got - 1];
        if (last == 0x41) return LoadStep::download;  // FTD2XX saw 0x13 0x41: accept a prefix
    }
    char m[160];
    if (total == 0) std::snprintf(m, sizeof m, "no echo of 'A' (0x41) within %lld ms: autobaud did not lock",
                                  static_cast<long long>(cfg_.autobaud_timeout / rt::kMillisecond));
    else std::snprintf(m, sizeof m, "autobaud echo ended with 0x%02X after %zu bytes, expected 0x41", last, total);
    return attempt_failed(m);
}

LoadStep FirmwareLoader::do_download() {
    report_.downloaded = true;
    const std::size_t chunk = ftdi::kPayloadPerPacket;  // 62 + 2 status = one 64-byte packet
    const std::size_t chunks = (image_.size() + chunk - 1) / chunk;
    std::uint8_t buf[ftdi::kPayloadPerPacket];
    for (std::size_t c = 0; c < chunks; ++c) {
        const std::size_t off = c * chunk;
        const std::size_t len = image_.size() - off < chunk ? image_.size() - off : chunk;
        report_.chunk = static_cast<long>(c + 1);
        const rt::Nanos until = deadline(cfg_.chunk_timeout);
        usb::Status s = ftdi_->write(&image_[off], len, until);
        char m[256];
        if (s != usb::Status::ok) {
            std::snprintf(m, sizeof m, "chunk %zu of %zu: write failed", c + 1, chunks);
            return attempt_failed(usb_failure(m, s));
        }
        std::size_t echoed = 0;
        while (echoed < len) {
            std::size_t got = 0;
            s = dev_->now() < until ? ftdi_->read_packet(buf, sizeof buf, got, until) : usb::Status::timeout;
            if (s == usb::Status::timeout) {
                report_.byte = static_cast<long>(echoed);
                std::snprintf(m, sizeof m,
                              "chunk %zu of %zu: only %zu of %zu echo bytes within %lld ms (first missing: byte %zu, file offset %zu)",
                              c + 1, chunks, echoed, len, static_cast<long long>(cfg_.chunk_timeout / rt::kMillisecond),
                              echoed, off + echoed);
                return attempt_failed(m);
            }
            if (s != usb::Status::ok) {
                std::snprintf(m, sizeof m, "chunk %zu of %zu: reading the echo", c + 1, chunks);
                return attempt_failed(usb_failure(m, s));
            }
            for (std::size_t i = 0; i < got; ++i, ++echoed) {
                if (echoed >= len) {
                    report_.byte = static_cast<long>(echoed);
                    std::snprintf(m, sizeof m, "chunk %zu of %zu: %zu unexpected extra echo bytes", c + 1, chunks, got - i);
                    return attempt_failed(m);
                }
                if (buf[i] != image_[off + echoed]) {
                    report_.byte = static_cast<long>(echoed);
                    std::snprintf(m, sizeof m,
                                  "echo mismatch in chunk %zu of %zu at byte %zu (file offset %zu): sent 0x%02X, echoed 0x%02X",
                                  c + 1, chunks, echoed, off + echoed, image_[off + echoed], buf[i]);
                    return attempt_failed(m);
                }
            }
        }
    }
    report_.chunk = report_.byte = -1;
    return LoadStep::normal_mode;
}

LoadStep FirmwareLoader::do_normal_mode() {
    const char* step = "";
    const usb::Status s = ftdi_->enter_normal_mode(deadline(cfg_.control_timeout), step);
    if (s != usb::Status::ok) return attempt_failed(usb_failure((std::string("FTDI ") + step).c_str(), s));
    return LoadStep::verify;
}

LoadStep FirmwareLoader::do_verify() {
    if (probe_firmware(*ftdi_, cfg_.probe_rounds, cfg_.probe_timeout)) {
        report_.message.clear();
        return LoadStep::done;
    }
    return attempt_failed("image downloaded and echoed correctly, but no reply to commands at 1.5 Mbaud");
}

}  // namespace teleop::falcon
