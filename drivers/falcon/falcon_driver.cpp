#include "drivers/falcon/falcon_driver.hpp"

#include <cmath>
#include <cstdio>

namespace teleop::falcon {

const char* to_string(Fault f) noexcept {
    switch (f) {
        case Fault::none: return "none";
        case Fault::not_started: return "not started";
        case Fault::disconnected: return "disconnected";
        case Fault::io_error: return "USB I/O error";
        case Fault::no_reply: return "no reply from firmware";
    }
    return "?";
}

std::string validate(const FalconConfig& c) {
    std::string e = validate(c.force);
    if (!e.empty()) return e;
    if (c.io_budget <= 0 || c.io_budget > rt::kSecond)
        return "falcon io_budget must be in (0, 1 s]; default 800 µs within the 1 ms tick";
    if (c.max_reads_per_tick < 1) return "falcon max_reads_per_tick must be ≥ 1 (default 8)";
    if (c.fault_after_missed < 1) return "falcon fault_after_missed must be ≥ 1 tick (default 20)";
    if (!(c.velocity_cutoff_hz > 0.0)) return "falcon velocity_cutoff_hz must be > 0 (default 50)";
    if (!(c.force_limit_n > 0.0) || !(c.force_limit_n <= kMaxForceN)) {
        char m[120];
        std::snprintf(m, sizeof m, "falcon force_limit_n must be in (0, %g] N, the Falcon's maximum force", kMaxForceN);
        return m;
    }
    if (c.fk.max_iterations < 1 || !(c.fk.tolerance_rad > 0.0))
        return "falcon FK needs max_iterations ≥ 1 and tolerance_rad > 0";
    if (c.loader.attempts < 1 || c.loader.handshake_tries < 1)
        return "falcon firmware attempts and handshake_tries must be ≥ 1";
    return {};
}

FalconDriver::FalconDriver(usb::Opener& opener, FalconConfig cfg)
    : opener_(opener), cfg_(std::move(cfg)), fk_(cfg_.geometry, cfg_.fk) {
    fk_.reset(cfg_.initial_guess);
}

FalconDriver::~FalconDriver() { stop(); }

std::string FalconDriver::start() {
    stop();
    const std::string e = validate(cfg_);
    if (!e.empty()) return "Falcon config: " + e;
    FirmwareLoader loader(opener_, cfg_.loader);
    load_ = loader.run(dev_);
    if (!load_.ok) return "Falcon start-up failed at " + std::string(to_string(load_.failed_step)) + ": " + load_.message;
    ftdi_ = std::make_unique<ftdi::Ftdi>(*dev_);
    rx_.clear();
    sample_ = FalconSample{};
    sample_.fault = Fault::none;
    fault_msg_[0] = '\0';
    consecutive_missed_ = 0;
    have_previous_ = false;
    fk_ = FkTracker(cfg_.geometry, cfg_.fk);
    fk_.reset(cfg_.initial_guess);
    force_.setZero();
    return {};
}

void FalconDriver::stop() noexcept {
    if (ftdi_ && dev_ && dev_->connected()) {
        Command zero;
        Frame f;
        encode_command(zero, f);
        last_command_ = zero;
        (void)ftdi_->write(f.data(), f.size(), dev_->now() + 10 * rt::kMillisecond);
    }
    ftdi_.reset();
    dev_.reset();
    if (sample_.fault == Fault::none) {
        sample_.fault = Fault::not_started;
        std::snprintf(fault_msg_, sizeof fault_msg_, "stopped");
    }
}

void FalconDriver::set_force(const Vec3& force) noexcept {
    if (!force.allFinite()) {
        ++counters_.rejected_forces;
        force_.setZero();
        return;
    }
    const double n = force.norm();
    if (n > cfg_.force_limit_n) {
        ++counters_.clamped_forces;
        force_ = force * (cfg_.force_limit_n / n);
        return;
    }
    force_ = force;
}

void FalconDriver::fail(Fault f, usb::Status s, const char* what) noexcept {
    if (sample_.fault == Fault::disconnected) return;
    sample_.fault = f;
    force_.setZero();
    if (f == Fault::disconnected)
        std::snprintf(fault_msg_, sizeof fault_msg_,
                      "Falcon disconnected during %s (%s); force output stopped: reconnect the USB cable and restart",
                      what, dev_ ? dev_->last_error() : "");
    else if (f == Fault::no_reply)
        std::snprintf(fault_msg_, sizeof fault_msg_,
                      "Falcon firmware stopped answering: %d ticks without a reply; sending zero force only",
                      consecutive_missed_);
    else
        std::snprintf(fault_msg_, sizeof fault_msg_, "Falcon USB %s failed: %s (%s); sending zero force only",
                      what, usb::to_string(s), dev_ ? dev_->last_error() : "");
}

Command FalconDriver::next_command() noexcept {
    Command c;
    const bool homed = sample_.homed;
    c.homing_mode = !homed;
    c.leds = homed ? cfg_.leds_homed : cfg_.leds_unhomed;
    const bool may_push = sample_.fault == Fault::none && (homed || cfg_.force_before_homed) &&
                          fk_.inverse_ok() && sample_.position_valid;
    if (may_push && force_.squaredNorm() > 0.0) {
        MotorCommands m;
        if (force_to_commands_from_inverse(fk_.jacobian_inverse(), force_, cfg_.force, m)) {
            c.motor = m.motor;
            if (m.saturated) ++counters_.saturated_commands;
        }
    }
    if (c.motor[0] == 0 && c.motor[1] == 0 && c.motor[2] == 0) ++counters_.zero_force_commands;
    return c;
}

bool FalconDriver::send(const Command& c, rt::Nanos deadline) noexcept {
    Frame f;
    encode_command(c, f);
    last_command_ = c;
    const usb::Status s = ftdi_->write(f.data(), f.size(), deadline);
    if (s == usb::Status::ok) return true;
    ++counters_.write_errors;
    // A write that merely ran out of time costs this tick's reply, like a lost one; anything
    // else means the link is broken.
    if (s != usb::Status::timeout)
        fail(s == usb::Status::disconnected ? Fault::disconnected : Fault::io_error, s, "command write");
    return false;
}

void FalconDriver::step(rt::Nanos now) noexcept {
    ++counters_.ticks;
    sample_.fresh = false;
    if (!ftdi_ || sample_.fault == Fault::disconnected) return;
    const rt::Nanos deadline = now + cfg_.io_budget;
    const bool sent = send(next_command(), deadline);
    if (sample_.fault == Fault::disconnected) {
        // The handle is gone; the zero-force command below documents intent and is what any
        // caller inspecting last_command() sees (the device's own timeout zeroes its motors).
        last_command_ = Command{};
        return;
    }
    if (!sent && sample_.fault == Fault::none) {
        ++counters_.missed_replies;
        if (++consecutive_missed_ >= cfg_.fault_after_missed)
            fail(Fault::no_reply, usb::Status::timeout, "command write");
        return;
    }
    std::uint8_t buf[ftdi::kPayloadPerPacket];
    Reply latest;
    int frames = 0;
    for (int r = 0; r < cfg_.max_reads_per_tick && frames == 0; ++r) {
        std::size_t got = 0;
        const usb::Status s = ftdi_->read_packet(buf, sizeof buf, got, deadline);
        if (s == usb::Status::timeout) break;
        if (s != usb::Status::ok) {
            ++counters_.read_errors;
            fail(s == usb::Status::disconnected ? Fault::disconnected : Fault::io_error, s, "reply read");
            if (sample_.fault == Fault::disconnected) {
                last_command_ = Command{};
                return;
            }
            break;
        }
        rx_.push(buf, got);
        Frame fr;
        while (rx_.pop(fr)) {
            Reply rep;
            if (decode_reply(fr.data(), rep) != FrameError::none) continue;
            latest = rep;
            ++frames;
        }
    }
    if (frames == 0) {
        ++counters_.missed_replies;
        if (++consecutive_missed_ >= cfg_.fault_after_missed && sample_.fault == Fault::none)
            fail(Fault::no_reply, usb::Status::timeout, "reply read");
        return;
    }
    counters_.replies += static_cast<std::uint64_t>(frames);
    if (frames > 1) counters_.extra_replies += static_cast<std::uint64_t>(frames - 1);
    consecutive_missed_ = 0;
    on_reply(latest, now);
}

void FalconDriver::on_reply(const Reply& r, rt::Nanos now) noexcept {
    sample_.fresh = true;
    sample_.encoders = r.encoder;
    sample_.buttons = r.buttons;
    sample_.homed = r.all_homed();
    const Vec3 theta(encoder_to_theta(r.encoder[0]), encoder_to_theta(r.encoder[1]),
                     encoder_to_theta(r.encoder[2]));
    const FkResult fk = fk_.update(theta);
    sample_.fk_iterations = fk.iterations;
    if (!fk.converged) {
        ++counters_.fk_failures;
        sample_.position_valid = false;  // the old position stays, flagged (libnifalcon hid this)
        return;
    }
    const Vec3& p = fk_.position();
    if (have_previous_ && sample_.position_valid) {
        const rt::Nanos gap = now - last_reply_time_;
        if (gap > 0) {
            if (gap != filter_gap_) {  // the gain depends on the gap only: 1 ms every tick
                const double dt = rt::to_seconds(gap);
                const double tau = 1.0 / (2.0 * kPi * cfg_.velocity_cutoff_hz);
                filter_gap_ = gap;
                filter_alpha_ = dt / (dt + tau);
                filter_alpha_per_s_ = filter_alpha_ / dt;
            }
            sample_.velocity += filter_alpha_per_s_ * (p - sample_.position) - filter_alpha_ * sample_.velocity;
        }
    } else {
        sample_.velocity.setZero();
    }
    have_previous_ = true;
    last_reply_time_ = now;
    sample_.position = p;
    sample_.position_valid = true;
}

}  // namespace teleop::falcon
