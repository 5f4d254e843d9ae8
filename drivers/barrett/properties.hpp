// Property ids by firmware version (shared/docs/barretthand-can.md §3). Names are logical; the
// number on the wire depends on (monitor or main firmware, VERS). Hand pucks use the Motor table.
#pragma once

#include <cstdint>
#include <string>

namespace teleop::barrett {

enum class Prop : std::uint8_t {
    VERS, ROLE, SN, ID, ERROR, STAT, ADDR, VALUE, LOCK,  // common / monitor
    MODE, TEMP, PTEMP, OTEMP, THERM, VBUS, IMOTOR, SG, GRPA, GRPB, GRPC, CMD, SAVE, LOAD, DEF,
    T, MT, V, MV, MCV, MOV, P, DP, E, OT, CT, M, DS, MECH, CTS, PIDX, HSG, LSG, IVEL, IOFF,
    HOLD, TSTOP, KP, KD, KI, ACCEL, JIDX, IPNM, HALLH, POLES, IKP, IKI, IKCOR, EN, JP, JOFST,
    TIE, ECMAX, ECMIN, TACT, TACTID, IHIT,
    kCount
};
inline constexpr int kPropCount = static_cast<int>(Prop::kCount);
inline constexpr std::uint8_t kNoProp = 0xFF;

const char* name(Prop p) noexcept;

// STAT values, MODE values, CMD values, ROLE fields.
inline constexpr std::int32_t kStatReset = 0, kStatError = 1, kStatReady = 2;
enum class Mode : std::int32_t { kIdle = 0, kDuty = 1, kTorque = 2, kPid = 3, kVelocity = 4, kTrapezoidal = 5 };
enum class Cmd : std::int32_t { kHome = 7, kHi = 13, kIc = 14, kIo = 15, kClose = 18, kMove = 19, kOpen = 20, kTerminate = 21 };
inline constexpr std::int32_t kRoleMask = 0x1F, kRoleBHand = 5;
inline constexpr std::int32_t kRoleStrainGauge = 0x0800, kRoleTactile = 0x1000;

struct PropertyTable {
    const char* layout;  // "monitor", "motor v132-174", "motor v175+"
    std::uint8_t id[kPropCount];
    bool wide[kPropCount];  // 32-bit property: SET/reply with DLC 6

    std::uint8_t operator[](Prop p) const noexcept { return id[static_cast<int>(p)]; }
    bool has(Prop p) const noexcept { return id[static_cast<int>(p)] != kNoProp; }
    bool is_wide(Prop p) const noexcept { return wide[static_cast<int>(p)]; }
    int set_dlc(Prop p) const noexcept { return is_wide(p) ? 6 : 4; }
    // Reverse lookup: the logical property for a wire id, or kCount.
    Prop find(std::uint8_t wire) const noexcept;
};

const PropertyTable& monitor_table() noexcept;
// The main-firmware table for VERS `version`, or nullptr with `why` naming the version and the puck.
const PropertyTable* motor_table(int version, int puck_id, std::string* why);

}  // namespace teleop::barrett
