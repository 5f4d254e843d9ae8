#include "drivers/hand_emu/puck_emu.hpp"

#include <cmath>

#include "drivers/barrett/convert.hpp"
#include "drivers/barrett/puck.hpp"

namespace teleop::hand_emu {

using barrett::Prop;

namespace {
constexpr double kSubDt = 1e-3 / PuckEmu::kSubsteps;  // s
constexpr double kServoRate = 200.0;                  // 1/s at the default KP (5 ms time constant)
constexpr bool read_only(Prop p) {
    return p == Prop::SG || p == Prop::TEMP || p == Prop::THERM || p == Prop::VBUS ||
           p == Prop::IMOTOR || p == Prop::ERROR || p == Prop::MECH || p == Prop::ROLE ||
           p == Prop::SN || p == Prop::VERS || p == Prop::PTEMP;
}
}  // namespace

PuckEmu::PuckEmu(can::EmuBus& bus, const PuckConfig& cfg, const FingerParams& fp)
    : bus_(bus), port_(bus.attach(*this)), cfg_(cfg), phys_(fp, cfg.q0), sg_(cfg.seed * 7919 + 17),
      // A version the driver has no table for still boots here (with the v175 numbering), so
      // the driver's refusal is what a test sees.
      main_table_(barrett::motor_table(cfg.version, cfg.id, nullptr)
                      ? barrett::motor_table(cfg.version, cfg.id, nullptr)
                      : barrett::motor_table(175, cfg.id, nullptr)) {
    const bool s = cfg.is_spread;
    v(Prop::VERS) = cfg.version;
    v(Prop::ROLE) = barrett::kRoleBHand | (cfg.strain_gauge ? barrett::kRoleStrainGauge : 0);
    v(Prop::SN) = 4000 + cfg.id;
    v(Prop::ID) = cfg.id;
    v(Prop::GRPA) = 0;
    v(Prop::GRPB) = 7;
    v(Prop::GRPC) = 5;  // pyHand's factory defaults
    v(Prop::MT) = 2200;
    v(Prop::MV) = s ? 50 : 200;
    v(Prop::MCV) = v(Prop::MOV) = 200;
    v(Prop::DP) = s ? 17975 : 45000;
    v(Prop::CT) = s ? 35950 : 195000;
    v(Prop::DS) = 25600;
    v(Prop::HOLD) = s ? 1 : 0;
    v(Prop::TSTOP) = s ? 150 : 50;
    v(Prop::KP) = s ? 1000 : 500;
    v(Prop::KD) = s ? 10000 : 2500;
    v(Prop::ACCEL) = 200;
    v(Prop::JIDX) = cfg.id - 3;
    v(Prop::IPNM) = 20000;
    v(Prop::CTS) = 4096;
    v(Prop::PIDX) = cfg.id - 10;
    v(Prop::OTEMP) = 60;
    v(Prop::TEMP) = 35;
    v(Prop::THERM) = 38;
    v(Prop::VBUS) = 48;
    v(Prop::HALLH) = 7;
    v(Prop::POLES) = 6;
    v(Prop::IVEL) = -75;
    v(Prop::STAT) = stat_;
    bus_.set_timer(port_, kPhysicsPeriod);
}

const barrett::PropertyTable& PuckEmu::table() const noexcept {
    return (stat_ == barrett::kStatReady && main_table_) ? *main_table_ : barrett::monitor_table();
}

std::int32_t PuckEmu::encoder() const noexcept {
    return static_cast<std::int32_t>(std::lround(phys_.state().motor - enc_offset_));
}

std::int32_t PuckEmu::secondary() const noexcept {
    return static_cast<std::int32_t>(
        std::lround(phys_.state().q * barrett::kSecondaryCountsPerRad - sec_offset_));
}

bool PuckEmu::listens_to(std::uint32_t id) const noexcept {
    const barrett::IdFields f = barrett::split_id(id);
    if (!f.group) return f.to == cfg_.id;  // FROM is ignored: hosts use 0 or 6
    if (f.to == 0) return true;
    if (stat_ != barrett::kStatReady) return false;
    return f.to == vals_[static_cast<int>(Prop::GRPA)] || f.to == vals_[static_cast<int>(Prop::GRPB)] ||
           f.to == vals_[static_cast<int>(Prop::GRPC)];
}

void PuckEmu::reply(const can::Frame& f, rt::Nanos at) noexcept {
    if (bus_.transmit(port_, f, at + cfg_.reply_latency) == can::TxStatus::kOk)
        ++counters_.replies;
    else
        ++counters_.tx_failed;
}

void PuckEmu::on_frame(const can::Frame& f, rt::Nanos at) noexcept {
    if (cfg_.silent || f.is_error() || f.is_extended() || !listens_to(f.id)) return;
    const barrett::IdFields idf = barrett::split_id(f.id);
    if (idf.group && (idf.to == barrett::kGroupPosition || idf.to == barrett::kGroupReply ||
                      idf.to == barrett::kGroupSecondary || idf.to == 8 || idf.to == 9))
        return;  // another puck's reply to a group this one is in (pyHand's GRPB = 7): not a request
    if (at < silent_until_) {
        ++counters_.ignored_while_silent;
        return;
    }
    ++counters_.requests;
    // Packed torque: the only 8-byte SET, decoded by PIDX.
    if (f.dlc == 8 && (f.data[0] & barrett::kSetBit) && table().find(f.data[0] & 0x7F) == Prop::T) {
        std::int32_t t[4];
        const int idx = vals_[static_cast<int>(Prop::PIDX)];
        if (idx >= 1 && idx <= 4 && barrett::decode_packed_torque(f, t))
            v(Prop::T) = t[idx - 1];
        else
            ++counters_.malformed;
        return;
    }
    barrett::Request r{};
    if (!barrett::parse_request(f, r)) {
        ++counters_.malformed;
        return;
    }
    const Prop p = table().find(r.prop);
    if (p == Prop::kCount) {
        // What a real puck does here is UNCONFIRMED (fact sheet §2); this one stays silent.
        ++counters_.unknown_property;
        return;
    }
    if (r.is_set)
        handle_set(p, r.value, at);
    else
        handle_get(p, at);
}

void PuckEmu::handle_get(Prop p, rt::Nanos at) noexcept {
    const barrett::PropertyTable& t = table();
    if (p == Prop::P && &t == main_table_) {
        // an injected encoder fault offsets what the encoders report, not what the servo uses
        const std::int32_t sec = secondary() + encoder_fault_;
        reply(barrett::encode_position_reply(cfg_.id, encoder() + encoder_fault_,
                                             cfg_.secondary_encoder && !cfg_.is_spread ? &sec : nullptr,
                                             cfg_.position_bit7),
              at);
        return;
    }
    if (p == Prop::SG) {
        last_sg_torque_ = cfg_.is_spread ? 0.0 : phys_.state().torque;
        const std::int32_t sample = sg_.sample(last_sg_torque_);  // the spread's: noise about mid-scale
        if (!strain_frozen_) v(Prop::SG) = sample;  // a frozen gauge repeats its last value
    }
    if (p == Prop::STAT) v(Prop::STAT) = stat_;
    reply(barrett::encode_property_reply(cfg_.id, t[p], vals_[static_cast<int>(p)], t.set_dlc(p)), at);
}

void PuckEmu::handle_set(Prop p, std::int32_t value, rt::Nanos at) noexcept {
    if (p == Prop::STAT) {
        if (stat_ == barrett::kStatReset && value == barrett::kStatReady && main_table_) {
            stat_ = barrett::kStatReady;
            silent_until_ = at + cfg_.wake_silence;  // the DSP boots its main firmware
        } else if (value == barrett::kStatReset) {
            stat_ = barrett::kStatReset;
            set_mode(0);
        }
        return;
    }
    if (stat_ != barrett::kStatReady || read_only(p)) {
        ++counters_.read_only_sets;
        return;
    }
    switch (p) {
        case Prop::MODE: set_mode(value); return;
        case Prop::CMD: command(value, at); return;
        case Prop::P:
            if (mode() == barrett::Mode::kPid && !homing_) setpoint_ = value;
            return;
        case Prop::M: start_move(value); return;
        default: v(p) = value; return;
    }
}

void PuckEmu::set_mode(std::int32_t m) noexcept {
    moving_ = false;
    homing_ = false;
    if (m == static_cast<int>(barrett::Mode::kPid) || m == static_cast<int>(barrett::Mode::kVelocity))
        setpoint_ = encoder();
    if (m == static_cast<int>(barrett::Mode::kTrapezoidal)) {
        start_move(vals_[static_cast<int>(Prop::E)]);
        return;
    }
    v(Prop::MODE) = m;
}

void PuckEmu::start_move(double target) noexcept {
    target_ = target;
    setpoint_ = encoder();
    sp_velocity_ = 0.0;
    moving_ = true;
    progress_ref_ = encoder();
    progress_at_ = now_;
    v(Prop::MODE) = static_cast<int>(barrett::Mode::kTrapezoidal);
}

void PuckEmu::end_move() noexcept {
    moving_ = false;
    if (vals_[static_cast<int>(Prop::HOLD)] != 0) {
        v(Prop::MODE) = static_cast<int>(barrett::Mode::kPid);
    } else {
        v(Prop::MODE) = static_cast<int>(barrett::Mode::kIdle);
    }
    setpoint_ = encoder();
}

void PuckEmu::command(std::int32_t cmd, rt::Nanos at) noexcept {
    switch (static_cast<barrett::Cmd>(cmd)) {
        case barrett::Cmd::kHi:
        case barrett::Cmd::kHome:
            homing_ = true;
            moving_ = false;
            progress_at_ = now_;
            v(Prop::MODE) = static_cast<int>(barrett::Mode::kTrapezoidal);
            silent_until_ = at + cfg_.hi_silence;
            return;
        case barrett::Cmd::kClose: start_move(vals_[static_cast<int>(Prop::CT)]); return;
        case barrett::Cmd::kOpen: start_move(vals_[static_cast<int>(Prop::OT)]); return;
        case barrett::Cmd::kMove: start_move(vals_[static_cast<int>(Prop::DP)]); return;
        case barrett::Cmd::kIc: start_move(encoder() + vals_[static_cast<int>(Prop::DS)]); return;
        case barrett::Cmd::kIo: start_move(encoder() - vals_[static_cast<int>(Prop::DS)]); return;
        case barrett::Cmd::kTerminate:
            homing_ = false;
            end_move();
            return;
    }
    ++counters_.unknown_property;
}

double PuckEmu::control(double dt) noexcept {
    const double mt = std::abs(static_cast<double>(vals_[static_cast<int>(Prop::MT)]));
    const double kp_default = cfg_.is_spread ? 1000.0 : 500.0;
    const double scale = kp_default * phys_.params().speed_per_unit / kServoRate;
    const double mv = std::abs(static_cast<double>(vals_[static_cast<int>(Prop::MV)]));
    const double dt_ms = dt * 1e3;
    double torque = 0.0;
    if (homing_) {
        torque = -0.5 * mt;  // drive into the open stop
        if (phys_.state().at_stop && phys_.state().q_drive <= 0.0) {
            enc_offset_ = phys_.state().motor;
            sec_offset_ = phys_.state().q * barrett::kSecondaryCountsPerRad;
            homing_ = false;
            setpoint_ = 0.0;
            v(Prop::MODE) = static_cast<int>(cfg_.is_spread ? barrett::Mode::kPid : barrett::Mode::kIdle);
            return 0.0;
        }
        return torque;
    }
    switch (mode()) {
        case barrett::Mode::kTorque: torque = vals_[static_cast<int>(Prop::T)]; break;
        case barrett::Mode::kVelocity: {
            double vel = vals_[static_cast<int>(Prop::V)];
            if (mv > 0.0 && std::abs(vel) > mv) vel = vel > 0 ? mv : -mv;
            setpoint_ += vel * dt_ms;
            [[fallthrough]];
        }
        case barrett::Mode::kPid:
            torque = vals_[static_cast<int>(Prop::KP)] * (setpoint_ - encoder()) / scale;
            break;
        case barrett::Mode::kTrapezoidal: {
            if (moving_) {
                const double acc = std::max(1.0, std::abs(static_cast<double>(vals_[static_cast<int>(Prop::ACCEL)])));
                const double vmax = mv > 0.0 ? mv : 1e6;
                const double dist = target_ - setpoint_;
                const double stop_v = std::sqrt(2.0 * acc * std::abs(dist));
                double want = std::min(vmax, stop_v) * (dist >= 0 ? 1.0 : -1.0);
                const double dv = acc * dt_ms;
                if (want > sp_velocity_ + dv) want = sp_velocity_ + dv;
                if (want < sp_velocity_ - dv) want = sp_velocity_ - dv;
                sp_velocity_ = want;
                double step = sp_velocity_ * dt_ms;
                if (std::abs(step) >= std::abs(dist)) step = dist;
                setpoint_ += step;
            }
            torque = vals_[static_cast<int>(Prop::KP)] * (setpoint_ - encoder()) / scale;
            break;
        }
        default: torque = 0.0; break;
    }
    if (torque > mt) torque = mt;
    if (torque < -mt) torque = -mt;
    return torque;
}

void PuckEmu::on_timer(rt::Nanos at) noexcept {
    now_ = at;
    if (cfg_.auto_wake > 0 && stat_ == barrett::kStatReset && at >= cfg_.auto_wake && main_table_)
        stat_ = barrett::kStatReady;
    for (int i = 0; i < kSubsteps; ++i) phys_.step(kSubDt, control(kSubDt));
    if (moving_) {
        const double enc = encoder();
        if (std::abs(target_ - setpoint_) < 0.5 && std::abs(target_ - enc) < 200.0) {
            end_move();
        } else if (std::abs(enc - progress_ref_) > 100.0) {
            progress_ref_ = enc;
            progress_at_ = at;
        } else if (vals_[static_cast<int>(Prop::TSTOP)] > 0 &&
                   at - progress_at_ > vals_[static_cast<int>(Prop::TSTOP)] * rt::kMillisecond) {
            end_move();  // stalled: TSTOP ms without progress ends the move
        }
    }
    bus_.set_timer(port_, at + kPhysicsPeriod);
}

}  // namespace teleop::hand_emu
