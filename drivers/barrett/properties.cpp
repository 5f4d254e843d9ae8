#include "drivers/barrett/properties.hpp"

#include <initializer_list>
#include <iterator>

namespace teleop::barrett {
namespace {

constexpr const char* kNames[kPropCount] = {
    "VERS", "ROLE", "SN", "ID", "ERROR", "STAT", "ADDR", "VALUE", "LOCK", "MODE", "TEMP", "PTEMP",
    "OTEMP", "THERM", "VBUS", "IMOTOR", "SG", "GRPA", "GRPB", "GRPC", "CMD", "SAVE", "LOAD", "DEF",
    "T", "MT", "V", "MV", "MCV", "MOV", "P", "DP", "E", "OT", "CT", "M", "DS", "MECH", "CTS", "PIDX",
    "HSG", "LSG", "IVEL", "IOFF", "HOLD", "TSTOP", "KP", "KD", "KI", "ACCEL", "JIDX", "IPNM", "HALLH",
    "POLES", "IKP", "IKI", "IKCOR", "EN", "JP", "JOFST", "TIE", "ECMAX", "ECMIN", "TACT", "TACTID",
    "IHIT"};

struct Entry {
    Prop p;
    std::uint8_t id;
    bool wide;
};

// Motor puck ids, firmware >= 175 (fact sheet §3 table; libbarrett, OWD, BHAPI and pyHand agree).
constexpr Entry kMotor175[] = {
    {Prop::VERS, 0, false},   {Prop::ROLE, 1, false},   {Prop::SN, 2, false},
    {Prop::ID, 3, false},     {Prop::ERROR, 4, false},  {Prop::STAT, 5, false},
    {Prop::ADDR, 6, false},   {Prop::VALUE, 7, false},  {Prop::MODE, 8, false},
    {Prop::TEMP, 9, false},   {Prop::PTEMP, 10, false}, {Prop::OTEMP, 11, false},
    {Prop::THERM, 20, false}, {Prop::VBUS, 21, false},  {Prop::IMOTOR, 22, false},
    {Prop::SG, 25, false},    {Prop::GRPA, 26, false},  {Prop::GRPB, 27, false},
    {Prop::GRPC, 28, false},  {Prop::CMD, 29, false},   {Prop::SAVE, 30, false},
    {Prop::LOAD, 31, false},  {Prop::DEF, 32, false},   {Prop::T, 42, false},
    {Prop::MT, 43, false},    {Prop::V, 44, false},     {Prop::MV, 45, false},
    {Prop::MCV, 46, false},   {Prop::MOV, 47, false},   {Prop::P, 48, true},
    {Prop::DP, 50, true},     {Prop::E, 52, true},      {Prop::OT, 54, true},
    {Prop::CT, 56, true},     {Prop::M, 58, true},      {Prop::DS, 60, false},
    {Prop::MECH, 66, true},   {Prop::CTS, 68, true},    {Prop::PIDX, 70, false},
    {Prop::HSG, 71, false},   {Prop::LSG, 72, false},   {Prop::IVEL, 73, false},
    {Prop::IOFF, 74, true},   {Prop::HOLD, 77, false},  {Prop::TSTOP, 78, false},
    {Prop::KP, 79, false},    {Prop::KD, 80, false},    {Prop::KI, 81, false},
    {Prop::ACCEL, 82, false}, {Prop::JIDX, 85, false},  {Prop::IPNM, 86, false},
    {Prop::HALLH, 88, true},  {Prop::POLES, 90, false}, {Prop::IKP, 91, false},
    {Prop::IKI, 92, false},   {Prop::IKCOR, 93, false}, {Prop::EN, 94, true},
    {Prop::JP, 96, true},     {Prop::JOFST, 98, true},  {Prop::TIE, 100, false},
    {Prop::ECMAX, 101, false}, {Prop::ECMIN, 102, false}, {Prop::TACT, 106, false},
    {Prop::TACTID, 107, false}, {Prop::IHIT, 108, false},
};

constexpr Entry kMonitor[] = {
    {Prop::VERS, 0, false}, {Prop::ROLE, 1, false},  {Prop::SN, 2, false},
    {Prop::ID, 3, false},   {Prop::ERROR, 4, false}, {Prop::STAT, 5, false},
    {Prop::ADDR, 6, false}, {Prop::VALUE, 7, false}, {Prop::LOCK, 8, false},
    {Prop::SAVE, 9, false}, {Prop::LOAD, 10, false},
};

PropertyTable build(const char* layout, const Entry* e, int n) {
    PropertyTable t{};
    t.layout = layout;
    for (auto& id : t.id) id = kNoProp;
    for (auto& w : t.wide) w = false;
    for (int i = 0; i < n; ++i) {
        t.id[static_cast<int>(e[i].p)] = e[i].id;
        t.wide[static_cast<int>(e[i].p)] = e[i].wide;
    }
    return t;
}

PropertyTable without(PropertyTable t, const char* layout, std::initializer_list<Prop> gone) {
    t.layout = layout;
    for (Prop p : gone) t.id[static_cast<int>(p)] = kNoProp;
    return t;
}

constexpr int n_of(const Entry* b, const Entry* e) { return static_cast<int>(e - b); }

const PropertyTable& table175() {
    static const PropertyTable t = build("motor v175+", kMotor175, n_of(std::begin(kMotor175), std::end(kMotor175)));
    return t;
}
// v132-174: same numbering, IHIT appears only at 175; TACT from 142, TACTID from 145.
const PropertyTable& table145() {
    static const PropertyTable t = without(table175(), "motor v145-174", {Prop::IHIT});
    return t;
}
const PropertyTable& table142() {
    static const PropertyTable t = without(table145(), "motor v142-144", {Prop::TACTID});
    return t;
}
const PropertyTable& table132() {
    static const PropertyTable t = without(table142(), "motor v132-141", {Prop::TACT});
    return t;
}

}  // namespace

const char* name(Prop p) noexcept {
    const int i = static_cast<int>(p);
    return (i >= 0 && i < kPropCount) ? kNames[i] : "?";
}

Prop PropertyTable::find(std::uint8_t wire) const noexcept {
    for (int i = 0; i < kPropCount; ++i)
        if (id[i] == wire) return static_cast<Prop>(i);
    return Prop::kCount;
}

const PropertyTable& monitor_table() noexcept {
    static const PropertyTable t = build("monitor", kMonitor, n_of(std::begin(kMonitor), std::end(kMonitor)));
    return t;
}

const PropertyTable* motor_table(int version, int puck_id, std::string* why) {
    if (version >= 175) return &table175();
    if (version >= 145) return &table145();
    if (version >= 142) return &table142();
    if (version >= 132) return &table132();
    if (why)
        *why = "puck " + std::to_string(puck_id) + " reports firmware version " +
               std::to_string(version) +
               ", which has no property table here (supported: 132-174 and 175+); update the "
               "puck firmware or add that version's layout to drivers/barrett/properties.cpp";
    return nullptr;
}

}  // namespace teleop::barrett
