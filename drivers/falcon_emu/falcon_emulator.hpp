// The emulated Novint Falcon: FT232R + DSP (boot stage, then firmware speaking the 16-byte
// protocol) + mechanism + operator's hand, behind usb::EmulatedFunction so the real driver
// talks to it through usb::EmulatedDevice. Steppable in the same virtual time as the driver
// (step(now) integrates the physics); exposes ground truth and scripts for tests and the demo.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "drivers/falcon/codec.hpp"
#include "drivers/falcon/frame_buffer.hpp"
#include "drivers/falcon_emu/boot_rom.hpp"
#include "drivers/falcon_emu/ftdi_chip.hpp"
#include "drivers/falcon_emu/mechanism.hpp"
#include "drivers/usb/emulated_device.hpp"
#include "rt/step.hpp"

namespace teleop::falcon_emu {

struct HandWaypoint {
    rt::Nanos t = 0;        // absolute virtual time
    Vec3 position{0, 0, 0.11};
    std::uint8_t buttons = 0;  // kButton* mask held from t on
};

// Runtime faults (boot-stage faults live in BootFaults).
struct LinkFaults {
    int drop_replies = 0;        // the next N replies are never sent (missed reply)
    int split_replies = 0;       // the next N replies are cut into two IN packets
    std::size_t split_at = 14;   // ... after this many bytes (PR #30's 14 + 2)
    int merge_replies = 0;       // the next N replies are held and sent with the following one
    int status_only_reads = 0;   // the next N IN reads return only the two status bytes, at once
    std::uint8_t stray[32] = {};  // bytes injected before the next reply
    std::size_t stray_len = 0;
    long unplug_after_outs = -1;  // unplug once this many more OUT transfers have arrived
    int timeout_outs = 0;         // the next N OUT transfers time out undelivered (bus stall)
};

struct EmulatorConfig {
    falcon::Geometry geometry;
    MechanismParams mechanism;
    HandParams hand;
    Vec3 start_position{0, 0, 0.11};
    std::uint64_t seed = 1;
    // Homing gesture [our model; the firmware's mechanism is unconfirmed]: with homing mode on,
    // an axis is homed once its arm angle rose above theta_out and then fell below theta_in
    // (grip pulled all the way out, then pushed in). Until then its encoder reads an offset.
    double homing_theta_out = 50.0 * falcon::kPi / 180.0;
    double homing_theta_in = 5.0 * falcon::kPi / 180.0;
    int max_power_up_offset = 400;  // |encoder offset| before homing, counts
    bool firmware_loaded = false;   // start as if already loaded (probe test)
    // [unconfirmed] A user reports the device drops out when not polled; we zero the motors
    // after this long without a command (0 = never).
    rt::Nanos command_timeout = 50 * rt::kMillisecond;
};

struct EmulatorCounters {
    std::uint64_t commands = 0, replies = 0, bad_command_bytes = 0, garbled_bytes = 0;
    std::uint64_t dropped_replies = 0, opens = 0, closes = 0, watchdog_trips = 0;
};

class FalconEmulator final : public usb::EmulatedFunction, public rt::Step {
public:
    explicit FalconEmulator(const EmulatorConfig& cfg = {});

    // rt::Step: integrates the mechanism from the previous call to `now`.
    void step(rt::Nanos now) noexcept override;

    // usb::EmulatedFunction
    rt::Nanos now() const noexcept override { return now_; }
    bool attached() const noexcept override { return attached_; }
    usb::Status on_control_out(std::uint8_t type, std::uint8_t request, std::uint16_t value,
                               std::uint16_t index) noexcept override;
    usb::Status on_bulk_out(std::uint8_t ep, const std::uint8_t* data, std::size_t n,
                            rt::Nanos deadline) noexcept override;
    usb::Status on_bulk_in(std::uint8_t ep, std::uint8_t* data, std::size_t capacity,
                           std::size_t& received, rt::Nanos deadline) noexcept override;
    void on_open() noexcept override { ++counters_.opens; }
    void on_close() noexcept override { ++counters_.closes; }

    // Power and cable.
    void unplug() noexcept { attached_ = false; }
    void plug() noexcept;
    void power_cycle() noexcept;  // DSP loses firmware and homing

    // The operator.
    void script_hand(std::vector<HandWaypoint> waypoints);  // start-up: allocates
    void set_hand_reference(const Vec3& p, const Vec3& v = Vec3::Zero()) noexcept;
    void set_buttons(std::uint8_t mask) noexcept { buttons_ = mask & 0x0F; }
    HandParams& hand() noexcept { return cfg_.hand; }

    // Faults.
    BootFaults& boot_faults() noexcept { return boot_.faults(); }
    LinkFaults& link_faults() noexcept { return link_; }
    void inject_stray(const std::uint8_t* bytes, std::size_t n) noexcept;

    // Ground truth.
    bool firmware_running() const noexcept { return boot_.state() == BootState::booted; }
    const BootRom& boot_rom() const noexcept { return boot_; }
    const Vec3& true_position() const noexcept { return mech_.position(); }
    const Vec3& true_velocity() const noexcept { return mech_.velocity(); }
    const Vec3& applied_force() const noexcept { return mech_.motor_force(); }
    const Vec3& hand_force() const noexcept { return mech_.hand_force(); }
    const Vec3& hand_reference() const noexcept { return hand_ref_; }
    const falcon::Command& last_command() const noexcept { return last_cmd_; }
    std::uint8_t homed_axes() const noexcept { return homed_; }
    std::uint8_t leds() const noexcept { return last_cmd_.leds; }
    std::uint8_t buttons() const noexcept { return buttons_; }
    std::array<std::int16_t, 3> encoders() const noexcept;
    Vec3 force_for(const std::array<std::int16_t, 3>& motor) const noexcept { return mech_.force_for(motor); }
    const FtdiChip& ftdi() const noexcept { return chip_; }
    const Mechanism& mechanism() const noexcept { return mech_; }
    const EmulatorCounters& counters() const noexcept { return counters_; }

private:
    static void boot_sink(void* ctx, const std::uint8_t* d, std::size_t n);
    void firmware_byte(std::uint8_t b) noexcept;
    void on_command(const falcon::Command& c) noexcept;
    void queue_reply(const falcon::Frame& f) noexcept;
    void update_homing() noexcept;
    void advance_wire(std::size_t bytes) noexcept;
    void follow_script(rt::Nanos t) noexcept;
    void reset_dsp() noexcept;

    EmulatorConfig cfg_;
    FtdiChip chip_;
    BootRom boot_;
    Mechanism mech_;
    falcon::FrameBuffer rx_{falcon::valid_command_prefix};
    LinkFaults link_;
    EmulatorCounters counters_;
    falcon::Command last_cmd_{};
    rt::Nanos last_cmd_time_ = 0;
    falcon::Frame held_{};
    bool holding_reply_ = false;
    bool attached_ = true;
    rt::Nanos now_ = 0, last_step_ = 0;
    bool stepped_ = false;
    std::uint8_t homed_ = 0, saw_out_ = 0, buttons_ = 0;
    std::array<int, 3> offset_{};
    std::uint64_t rng_;
    std::vector<HandWaypoint> script_;
    std::size_t cursor_ = 0;
    Vec3 hand_ref_{0, 0, 0.11}, hand_ref_v_{0, 0, 0};
};

}  // namespace teleop::falcon_emu
