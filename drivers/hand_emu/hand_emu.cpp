#include "drivers/hand_emu/hand_emu.hpp"

#include "drivers/barrett/convert.hpp"
#include "drivers/barrett/puck.hpp"

namespace teleop::hand_emu {

HandEmu::HandEmu(can::EmuBus& bus, const HandEmuConfig& cfg) {
    for (int d = 0; d < 4; ++d) {
        const auto i = static_cast<std::size_t>(d);
        if (!cfg.present[i]) continue;
        const bool spread = d == 3;
        PuckConfig pc;
        pc.id = barrett::kFirstHandId + d;
        pc.version = cfg.versions[i] ? cfg.versions[i] : cfg.version;
        pc.strain_gauge = cfg.strain_gauges && !spread;
        pc.secondary_encoder = cfg.secondary_encoders && !spread;
        pc.is_spread = spread;
        pc.silent = cfg.silent[i];
        pc.position_bit7 = cfg.position_bit7;
        pc.reply_latency = cfg.reply_latency;
        pc.wake_silence = cfg.wake_silence;
        pc.hi_silence = cfg.hi_silence;
        pc.auto_wake = cfg.auto_wake;
        pc.q0 = cfg.q0[i];
        pc.seed = cfg.seed * 4 + static_cast<std::uint64_t>(d);
        FingerParams fp;
        fp.counts_per_rad = spread ? barrett::kSpreadCountsPerRad : barrett::kInnerCountsPerRad;
        fp.q_max = spread ? barrett::kSpreadMax : barrett::kInnerMax;
        fp.drive_stiffness = cfg.drive_stiffness;
        fp.units_per_nm = 20000.0 / (spread ? barrett::kSpreadRatio : barrett::kInnerRatio);
        fp.breakaway_torque = spread ? 0.0 : cfg.breakaway_torque;
        pucks_[i] = std::make_unique<PuckEmu>(bus, pc, fp);
    }
    place_object(cfg.object);
}

HandEmu::~HandEmu() = default;

void HandEmu::place_object(const HuntCrossley* o) noexcept {
    object_ = o;
    for (int d = 0; d < 3; ++d)
        if (pucks_[static_cast<std::size_t>(d)])
            pucks_[static_cast<std::size_t>(d)]->set_object(o, o ? o->contact_angle[d] : 0.0);
}

DigitTruth HandEmu::truth(int d) const noexcept {
    const PuckEmu* p = puck(d);
    if (!p) return DigitTruth{0.0, 0.0, false, false};
    const FingerState& s = p->physics().state();
    return DigitTruth{s.q, s.torque, s.in_contact, s.broken_away};
}

}  // namespace teleop::hand_emu
