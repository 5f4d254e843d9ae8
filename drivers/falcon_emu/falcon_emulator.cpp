#include "drivers/falcon_emu/falcon_emulator.hpp"

#include <algorithm>
#include <cmath>

#include "drivers/falcon/ftdi.hpp"

namespace teleop::falcon_emu {

namespace ftdi = falcon::ftdi;

namespace {
std::uint64_t splitmix(std::uint64_t& s) {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
}  // namespace

FalconEmulator::FalconEmulator(const EmulatorConfig& cfg)
    : cfg_(cfg), mech_(cfg.geometry, cfg.mechanism), rng_(cfg.seed) {
    boot_.set_sink(&FalconEmulator::boot_sink, this);
    mech_.reset(cfg_.start_position);
    hand_ref_ = cfg_.start_position;
    reset_dsp();
    if (cfg_.firmware_loaded) boot_.set_booted();
}

void FalconEmulator::boot_sink(void* ctx, const std::uint8_t* d, std::size_t n) {
    static_cast<FalconEmulator*>(ctx)->chip_.push(d, n);
}

void FalconEmulator::reset_dsp() noexcept {
    boot_.power_off();
    homed_ = saw_out_ = 0;
    rx_.clear();
    last_cmd_ = falcon::Command{};
    holding_reply_ = false;
    const int m = std::max(0, cfg_.max_power_up_offset);
    for (auto& o : offset_) o = m == 0 ? 0 : static_cast<int>(splitmix(rng_) % (2u * m + 1)) - m;
}

void FalconEmulator::plug() noexcept {
    attached_ = true;
    chip_.reset();  // re-enumeration: FTDI registers back to defaults, DSP keeps running
}

void FalconEmulator::power_cycle() noexcept {
    chip_.reset();
    reset_dsp();
}

void FalconEmulator::advance_wire(std::size_t bytes) noexcept {
    const double seconds = static_cast<double>(bytes) * 10.0 / chip_.baud();  // 8N1: 10 bits
    now_ += static_cast<rt::Nanos>(seconds * 1e9);
}

usb::Status FalconEmulator::on_control_out(std::uint8_t type, std::uint8_t request,
                                           std::uint16_t value, std::uint16_t index) noexcept {
    if (type != usb::kRequestTypeVendorOut) return usb::Status::stall;
    bool dtr_rose = false;
    const usb::Status s = chip_.control(request, value, index, dtr_rose);
    if (dtr_rose) {
        // Our model: DTR drives the DSP's reset into its boot stage; firmware and homing are lost.
        reset_dsp();
        boot_.reset();
    }
    return s;
}

usb::Status FalconEmulator::on_bulk_out(std::uint8_t ep, const std::uint8_t* data, std::size_t n,
                                        rt::Nanos deadline) noexcept {
    if (ep != ftdi::kEndpointOut) return usb::Status::stall;
    if (link_.timeout_outs > 0) {
        --link_.timeout_outs;
        now_ = std::max(now_, deadline);
        return usb::Status::timeout;
    }
    advance_wire(n);
    const std::uint16_t divisor = chip_.registers().baud_divisor;
    if (firmware_running()) {
        if (divisor != ftdi::kDivisorNormal) {
            counters_.garbled_bytes += n;  // wrong rate: framing errors, nothing understood
            chip_.flag_line_error(0x08);
        } else {
            const std::uint64_t before = rx_.counters().discarded_bytes;
            rx_.push(data, n);
            falcon::Frame f;
            while (rx_.pop(f)) {
                falcon::Command c;
                if (falcon::decode_command(f.data(), c) == falcon::FrameError::none) on_command(c);
            }
            counters_.bad_command_bytes += rx_.counters().discarded_bytes - before;
        }
    } else {
        for (std::size_t i = 0; i < n; ++i) boot_.receive(data[i], divisor);
    }
    if (link_.unplug_after_outs > 0 && --link_.unplug_after_outs == 0) unplug();
    return usb::Status::ok;
}

usb::Status FalconEmulator::on_bulk_in(std::uint8_t ep, std::uint8_t* data, std::size_t capacity,
                                       std::size_t& received, rt::Nanos deadline) noexcept {
    received = 0;
    if (ep != ftdi::kEndpointIn) return usb::Status::stall;
    if (link_.status_only_reads > 0) {  // a status-only packet already in flight
        --link_.status_only_reads;
        received = chip_.take_packet(data, std::min<std::size_t>(capacity, ftdi::kStatusBytes));
        return usb::Status::ok;
    }
    if (chip_.pending() == 0) {
        // Nothing to send: the chip answers with a status-only packet when its latency timer
        // runs out, unless the host gives up first.
        const rt::Nanos latency = static_cast<rt::Nanos>(chip_.registers().latency_ms) * rt::kMillisecond;
        if (now_ + latency > deadline) {
            now_ = std::max(now_, deadline);
            return usb::Status::timeout;
        }
        now_ += latency;
        received = chip_.take_packet(data, std::min<std::size_t>(capacity, ftdi::kStatusBytes));
        return usb::Status::ok;
    }
    received = chip_.take_packet(data, std::min(capacity, ftdi::kPacketSize));
    return usb::Status::ok;
}

void FalconEmulator::on_command(const falcon::Command& c) noexcept {
    ++counters_.commands;
    last_cmd_ = c;
    last_cmd_time_ = now_;
    falcon::Reply r;
    r.encoder = encoders();
    r.buttons = buttons_;
    r.homed = homed_;
    falcon::Frame f;
    falcon::encode_reply(r, f);
    queue_reply(f);
}

void FalconEmulator::queue_reply(const falcon::Frame& f) noexcept {
    if (link_.stray_len > 0) {
        chip_.push(link_.stray, link_.stray_len);
        link_.stray_len = 0;
    }
    if (link_.drop_replies > 0) {
        --link_.drop_replies;
        ++counters_.dropped_replies;
        return;
    }
    if (!holding_reply_ && link_.merge_replies > 0) {
        --link_.merge_replies;
        held_ = f;
        holding_reply_ = true;
        return;
    }
    if (holding_reply_) {
        chip_.push(held_.data(), held_.size());
        holding_reply_ = false;
        ++counters_.replies;
    }
    if (link_.split_replies > 0) {
        --link_.split_replies;
        const std::size_t k = std::min(link_.split_at, f.size());
        chip_.push(f.data(), k);
        chip_.mark_break();
        chip_.push(f.data() + k, f.size() - k);
    } else {
        chip_.push(f.data(), f.size());
    }
    ++counters_.replies;
}

void FalconEmulator::inject_stray(const std::uint8_t* bytes, std::size_t n) noexcept {
    n = std::min(n, sizeof link_.stray);
    std::copy(bytes, bytes + n, link_.stray);
    link_.stray_len = n;
}

std::array<std::int16_t, 3> FalconEmulator::encoders() const noexcept {
    std::array<std::int16_t, 3> e{};
    const Vec3& th = mech_.arm_angles();
    for (std::size_t i = 0; i < 3; ++i) {
        long c = std::lround(falcon::theta_to_counts(th[static_cast<int>(i)]));
        if ((homed_ & (1u << i)) == 0) c += offset_[i];
        e[i] = static_cast<std::int16_t>(std::clamp<long>(c, -32768, 32767));
    }
    return e;
}

void FalconEmulator::update_homing() noexcept {
    if (!firmware_running() || !last_cmd_.homing_mode) return;
    const Vec3& th = mech_.arm_angles();
    for (unsigned i = 0; i < 3; ++i) {
        const std::uint8_t bit = static_cast<std::uint8_t>(1u << i);
        if (th[static_cast<int>(i)] > cfg_.homing_theta_out) saw_out_ |= bit;
        if ((saw_out_ & bit) && th[static_cast<int>(i)] < cfg_.homing_theta_in) homed_ |= bit;
    }
}

void FalconEmulator::script_hand(std::vector<HandWaypoint> waypoints) {
    std::stable_sort(waypoints.begin(), waypoints.end(),
                     [](const HandWaypoint& a, const HandWaypoint& b) { return a.t < b.t; });
    script_ = std::move(waypoints);
    cursor_ = 0;
}

void FalconEmulator::set_hand_reference(const Vec3& p, const Vec3& v) noexcept {
    script_.clear();  // a direct reference replaces the script (clear keeps capacity: no free)
    hand_ref_ = p;
    hand_ref_v_ = v;
}

void FalconEmulator::follow_script(rt::Nanos t) noexcept {
    if (script_.empty()) return;
    while (cursor_ + 1 < script_.size() && script_[cursor_ + 1].t <= t) ++cursor_;
    const HandWaypoint& a = script_[cursor_];
    if (t < a.t) {  // before the first waypoint: hold it
        hand_ref_ = a.position;
        hand_ref_v_.setZero();
        return;
    }
    buttons_ = a.buttons & 0x0F;
    if (cursor_ + 1 >= script_.size()) {
        hand_ref_ = a.position;
        hand_ref_v_.setZero();
        return;
    }
    const HandWaypoint& b = script_[cursor_ + 1];
    const double span = rt::to_seconds(b.t - a.t);
    const double s = rt::to_seconds(t - a.t) / span;
    hand_ref_ = a.position + s * (b.position - a.position);
    hand_ref_v_ = (b.position - a.position) / span;
}

void FalconEmulator::step(rt::Nanos now) noexcept {
    if (!stepped_) {
        stepped_ = true;
        last_step_ = now;
    }
    const double dt = std::clamp(rt::to_seconds(now - last_step_), 0.0, 0.01);
    follow_script(now);
    std::array<std::int16_t, 3> motor{};
    if (firmware_running()) {
        motor = last_cmd_.motor;
        if (cfg_.command_timeout > 0 && now - last_cmd_time_ > cfg_.command_timeout &&
            (motor[0] | motor[1] | motor[2]) != 0) {
            ++counters_.watchdog_trips;
            last_cmd_.motor = {};
            motor = {};
        }
    }
    mech_.advance(dt, motor, hand_ref_, hand_ref_v_, cfg_.hand);
    update_homing();
    last_step_ = now;
    now_ = std::max(now_, now);
}

}  // namespace teleop::falcon_emu
