// The master's Falcon driver. start() (start-up code) opens the device, probes for running
// firmware and loads it if needed. step(now) is the 1 kHz I/O step: write one command, read its
// reply within the tick, decode, forward kinematics → grip position, Jacobian for the next force
// command; homing mode and red LED until all three axes report homed, then green LED and forces.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "drivers/falcon/codec.hpp"
#include "drivers/falcon/firmware_loader.hpp"
#include "drivers/falcon/force_limit.hpp"
#include "drivers/falcon/fk_tracker.hpp"
#include "drivers/falcon/force_map.hpp"
#include "drivers/falcon/frame_buffer.hpp"
#include "drivers/falcon/ftdi.hpp"
#include "drivers/falcon/kinematics.hpp"
#include "rt/step.hpp"

namespace teleop::falcon {

struct FalconConfig {
    Geometry geometry;
    ForceMapConfig force;
    FkConfig fk;
    LoaderConfig loader;
    rt::Nanos io_budget = 800 * rt::kMicrosecond;  // deadline for write + reply, from the tick's now
    int max_reads_per_tick = 8;
    int fault_after_missed = 20;  // consecutive ticks without a reply → Fault::no_reply
    double velocity_cutoff_hz = 50.0;
    bool force_before_homed = false;  // [unconfirmed] what the firmware does then; default: no force
    // Largest force magnitude passed on [N]; larger requests are scaled down (direction kept).
    // At most the hardware's ceiling (drivers/falcon/force_limit.hpp); the wiring lowers it to
    // the config's control.force.falcon_force_limit_n.
    double force_limit_n = kMaxForceN;
    std::uint8_t leds_unhomed = kLedRed;
    std::uint8_t leds_homed = kLedGreen;
    Vec3 initial_guess{0, 0, 0.11};  // FK start before the first reply (workspace centre)
};

// Empty when usable, else which value is wrong and what to set it to.
std::string validate(const FalconConfig& c);

enum class Fault : std::uint8_t { none, not_started, disconnected, io_error, no_reply };
const char* to_string(Fault f) noexcept;

struct FalconSample {
    Vec3 position{0, 0, 0};  // grip position P_m in the Falcon frame [m]
    Vec3 velocity{0, 0, 0};  // low-pass filtered difference [m/s]
    std::uint8_t buttons = 0;    // kButton* mask
    bool homed = false;          // all three axes
    bool position_valid = false; // FK converged on this tick's (or the latest) reply
    bool fresh = false;          // a reply arrived this tick
    Fault fault = Fault::not_started;
    std::array<std::int16_t, 3> encoders{};
    int fk_iterations = 0;       // FK steps on the latest reply (the free J⁻¹Δθ step counts; diagnostic)
};

struct FalconCounters {
    std::uint64_t ticks = 0, replies = 0, missed_replies = 0, extra_replies = 0;
    std::uint64_t write_errors = 0, read_errors = 0, fk_failures = 0, saturated_commands = 0;
    std::uint64_t rejected_forces = 0, clamped_forces = 0, zero_force_commands = 0;
};

class FalconDriver final : public rt::Step {
public:
    FalconDriver(usb::Opener& opener, FalconConfig cfg);
    ~FalconDriver() override;

    // Start-up: "" on success, else a specific message (which step failed, how to fix it).
    std::string start();
    const LoadReport& load_report() const noexcept { return load_; }
    // Best-effort zero-force command, then close. Start-up/shutdown code.
    void stop() noexcept;

    // Desired force on the grip [N], Falcon frame; applied from the next step on.
    void set_force(const Vec3& force) noexcept;
    void step(rt::Nanos now) noexcept override;

    const FalconSample& sample() const noexcept { return sample_; }
    const FalconCounters& counters() const noexcept { return counters_; }
    const Command& last_command() const noexcept { return last_command_; }  // last one handed to USB
    const char* fault_message() const noexcept { return fault_msg_; }
    const ftdi::FtdiCounters& ftdi_counters() const noexcept {
        static const ftdi::FtdiCounters kNone{};
        return ftdi_ ? ftdi_->counters() : kNone;
    }
    const FrameBufferCounters& frame_counters() const noexcept { return rx_.counters(); }
    const FalconConfig& config() const noexcept { return cfg_; }

private:
    bool send(const Command& c, rt::Nanos deadline) noexcept;
    void fail(Fault f, usb::Status s, const char* what) noexcept;
    void on_reply(const Reply& r, rt::Nanos now) noexcept;
    Command next_command() noexcept;

    usb::Opener& opener_;
    FalconConfig cfg_;
    LoadReport load_;
    std::unique_ptr<usb::Device> dev_;
    std::unique_ptr<ftdi::Ftdi> ftdi_;
    FrameBuffer rx_;
    FalconSample sample_;
    FalconCounters counters_;
    Command last_command_{};
    Vec3 force_{0, 0, 0};
    FkTracker fk_;  // last solution, its Jacobian and inverse (the force map's J⁻ᵀ)
    int consecutive_missed_ = 0;
    rt::Nanos last_reply_time_ = 0;
    bool have_previous_ = false;
    rt::Nanos filter_gap_ = 0;  // the velocity low-pass's gains for this gap between replies
    double filter_alpha_ = 0, filter_alpha_per_s_ = 0;
    char fault_msg_[256] = "not started";
};

}  // namespace teleop::falcon
