// One hand puck on the emulated bus, speaking the protocol as the fact sheet's emulator checklist
// says: monitor firmware until STAT = 2, property tables by VERS, replies on group 6 (DLC 4/6) and
// group 3 (packed 22-bit, bit 7 set, 6 bytes with a secondary encoder), silence after wake and
// after HI, modes IDLE/TORQUE/PID/VELOCITY/TRAPEZOIDAL, CMD HI/C/O/M/T/IC/IO, TSTOP, MT/MV. It
// also runs its digit's physics on a 1 kHz bus timer (4 sub-steps), so the emulated hand lives in
// the bus's virtual time.
#pragma once

#include <cstdint>

#include "drivers/barrett/properties.hpp"
#include "drivers/can/emu_bus.hpp"
#include "drivers/hand_emu/finger_physics.hpp"
#include "drivers/hand_emu/strain_gauge.hpp"
#include "rt/time.hpp"

namespace teleop::hand_emu {

struct PuckConfig {
    int id = 11;
    int version = 175;
    bool strain_gauge = true;   // ROLE option bit 0x0800
    bool secondary_encoder = true;
    bool is_spread = false;
    bool silent = false;        // on the bus, never answers (a dead puck)
    bool position_bit7 = true;  // byte0/byte3 bit 7 of position replies (fact sheet §2 CONFLICT)
    rt::Nanos reply_latency = 75 * rt::kMicrosecond;
    rt::Nanos wake_silence = 100 * rt::kMillisecond;
    rt::Nanos hi_silence = 600 * rt::kMillisecond;  // "at least 0.5 s" (LB3 commit 3e8e196)
    rt::Nanos auto_wake = 0;     // > 0: enter main firmware on its own after this long
    double q0 = 0.3;             // joint angle at power-up [rad]
    std::uint64_t seed = 1;
};

struct PuckCounters {
    std::uint64_t requests = 0;
    std::uint64_t replies = 0;
    std::uint64_t ignored_while_silent = 0;
    std::uint64_t unknown_property = 0;
    std::uint64_t malformed = 0;
    std::uint64_t read_only_sets = 0;
    std::uint64_t tx_failed = 0;
};

class PuckEmu final : public can::EmuNode {
public:
    static constexpr rt::Nanos kPhysicsPeriod = rt::kMillisecond;
    static constexpr int kSubsteps = 4;

    PuckEmu(can::EmuBus& bus, const PuckConfig& cfg, const FingerParams& fp);

    void on_frame(const can::Frame& f, rt::Nanos at) noexcept override;
    void on_timer(rt::Nanos at) noexcept override;

    void set_object(const HuntCrossley* o, double contact_angle) noexcept { phys_.set_object(o, contact_angle); }
    const FingerPhysics& physics() const noexcept { return phys_; }
    const PuckConfig& config() const noexcept { return cfg_; }
    const PuckCounters& counters() const noexcept { return counters_; }
    std::int32_t value(barrett::Prop p) const noexcept { return vals_[static_cast<int>(p)]; }
    bool awake() const noexcept { return stat_ == barrett::kStatReady; }
    barrett::Mode mode() const noexcept { return static_cast<barrett::Mode>(vals_[static_cast<int>(barrett::Prop::MODE)]); }
    std::int32_t encoder() const noexcept;
    std::int32_t secondary() const noexcept;
    // Ground truth of the last strain sample (true torque it was taken from).
    double last_sg_true_torque() const noexcept { return last_sg_torque_; }
    // Sensor faults (issue 15's matrix), between ticks: the strain gauge repeats its last value
    // while frozen; the encoders' replies read `counts` off the truth (both encoders).
    void freeze_strain(bool on) noexcept { strain_frozen_ = on; }
    void offset_encoders(std::int32_t counts) noexcept { encoder_fault_ = counts; }

private:
    std::int32_t& v(barrett::Prop p) noexcept { return vals_[static_cast<int>(p)]; }
    const barrett::PropertyTable& table() const noexcept;
    void handle_get(barrett::Prop p, rt::Nanos at) noexcept;
    void handle_set(barrett::Prop p, std::int32_t value, rt::Nanos at) noexcept;
    void start_move(double target) noexcept;
    void end_move() noexcept;
    void command(std::int32_t cmd, rt::Nanos at) noexcept;
    void set_mode(std::int32_t m) noexcept;
    double control(double dt) noexcept;  // motor torque [puck units] for one sub-step
    void reply(const can::Frame& f, rt::Nanos at) noexcept;
    bool listens_to(std::uint32_t id) const noexcept;

    can::EmuBus& bus_;
    int port_;
    PuckConfig cfg_;
    FingerPhysics phys_;
    StrainGauge sg_;
    const barrett::PropertyTable* main_table_;
    std::int32_t vals_[barrett::kPropCount] = {};
    std::int32_t stat_ = barrett::kStatReset;
    rt::Nanos silent_until_ = 0;
    // servo
    double enc_offset_ = 0.0;  // physics motor count that reads as encoder 0
    double sec_offset_ = 0.0;
    double setpoint_ = 0.0;    // encoder counts
    double sp_velocity_ = 0.0; // counts/ms, trapezoidal profile
    double target_ = 0.0;
    bool moving_ = false;
    bool homing_ = false;
    double progress_ref_ = 0.0;
    rt::Nanos progress_at_ = 0;
    rt::Nanos now_ = 0;
    double last_sg_torque_ = 0.0;
    bool strain_frozen_ = false;
    std::int32_t encoder_fault_ = 0;
    PuckCounters counters_;
};

}  // namespace teleop::hand_emu
