// Start-up (fact sheet §4): enumerate, wake one puck at a time, check VERS and ROLE, set groups,
// HI the fingers then the spread honouring their silence, then position streaming (MODE 3).
// Runs on the bus's time line (virtual on the emulated bus), allocates freely, and names what
// failed and how to fix it.
#include <string>

#include "drivers/barrett/hand_impl.hpp"

namespace teleop::barrett {
namespace {
std::string puck_name(int id) {
    const int d = id - kFirstHandId;
    return "puck " + std::to_string(id) + (d >= 0 && d < kDigits ? std::string(" (") + digit_name(d) + ")" : "");
}
}  // namespace

std::string Hand::Impl::bus_problem() const {
    const can::BusState s = bus->state();
    if (s == can::BusState::kBusOff || s == can::BusState::kDown) return can::describe(s);
    return "";
}

bool Hand::Impl::send_or_note(const can::Frame& f, std::string& err) {
    const can::TxStatus s = bus->send(f);
    if (s == can::TxStatus::kOk) return true;
    err = std::string("cannot send on the CAN bus (") + can::to_string(s) + "): " + can::describe(bus->state());
    return false;
}

void Hand::Impl::wait(rt::Nanos d) {
    const rt::Nanos until = bus->now() + d;
    can::Frame f;
    while (bus->now() < until) {
        if (bus->receive(f, until - bus->now()) != can::RxStatus::kFrame && bus->now() < until) {
            if (!bus_problem().empty()) return;
        }
    }
}

bool Hand::Impl::get(int id, std::uint8_t wire_prop, std::int32_t& value, rt::Nanos timeout) {
    std::string err;
    if (!send_or_note(encode_get(directed_id(kHostId, id), wire_prop), err)) return false;
    const rt::Nanos until = bus->now() + timeout;
    can::Frame f;
    while (bus->now() < until) {
        if (bus->receive(f, until - bus->now()) != can::RxStatus::kFrame) {
            if (!bus_problem().empty()) return false;
            continue;
        }
        PropertyReply r{};
        if (decode_property_reply(f, r) == DecodeStatus::kOk && r.from == id && r.prop == wire_prop) {
            value = r.value;
            return true;
        }
    }
    return false;
}

std::string Hand::Impl::enumerate() {
    const std::uint8_t stat = monitor_table()[Prop::STAT];  // the same id in every table
    for (int id = kMinPuckId; id <= kMaxPuckId; ++id) {
        std::int32_t v = 0;
        if (get(id, stat, v, cfg.probe_timeout)) report.found[id] = v + 1;
        if (const std::string b = bus_problem(); !b.empty()) return "enumerating pucks: " + b;
    }
    report.t_enumerated = bus->now();
    for (int d = 0; d < kDigits; ++d) {
        const int id = kFirstHandId + d;
        if (report.found[id] == 0)
            return puck_name(id) + " did not answer GET STAT within " +
                   std::to_string(cfg.probe_timeout / rt::kMicrosecond) +
                   " us while enumerating ids 1-31; check the hand's power and CAN cable, the "
                   "termination switch, and that the hand supply is in CAN mode";
    }
    return "";
}

std::string Hand::Impl::wake() {
    const std::uint8_t stat = monitor_table()[Prop::STAT];
    std::string err;
    bool woke = false;
    for (int d = 0; d < kDigits; ++d) {
        const int id = kFirstHandId + d;
        if (report.found[id] - 1 != kStatReset) continue;
        // One at a time, 10 ms apart: talking while transceivers come up can drive us bus-off.
        if (woke) wait(cfg.wake_gap);
        report.t_wake[d] = bus->now();
        if (!send_or_note(encode_set(directed_id(kHostId, id), stat, kStatReady, 4), err))
            return "waking " + puck_name(id) + ": " + err;
        woke = true;
    }
    if (woke) wait(cfg.wake_wait);
    for (int d = 0; d < kDigits; ++d) {
        const int id = kFirstHandId + d;
        std::int32_t v = -1;
        if (!get(id, stat, v, cfg.get_timeout))
            return puck_name(id) + " did not answer GET STAT after the wake-up; power-cycle the hand";
        if (v != kStatReady)
            return puck_name(id) + " reports STAT " + std::to_string(v) +
                   " after STAT = 2 (expected 2 = ready); its main firmware did not start";
    }
    report.t_awake = bus->now();
    return "";
}

std::string Hand::Impl::check_firmware() {
    const PropertyTable* first = nullptr;
    for (int d = 0; d < kDigits; ++d) {
        const int id = kFirstHandId + d;
        std::int32_t vers = 0, role = 0;
        if (!get(id, monitor_table()[Prop::VERS], vers, cfg.get_timeout))
            return puck_name(id) + " did not answer GET VERS";
        if (!get(id, monitor_table()[Prop::ROLE], role, cfg.get_timeout))
            return puck_name(id) + " did not answer GET ROLE";
        std::string why;
        const PropertyTable* t = motor_table(vers, id, &why);
        if (!t) return why;
        if ((role & kRoleMask) != kRoleBHand)
            return puck_name(id) + " has ROLE " + std::to_string(role) + " (role " +
                   std::to_string(role & kRoleMask) + "), not 5 = BarrettHand; is this a WAM puck?";
        if (first) {
            for (Prop p : {Prop::HOLD, Prop::CMD, Prop::MODE, Prop::P, Prop::T, Prop::SG, Prop::GRPB})
                if ((*t)[p] != (*first)[p])
                    return puck_name(id) + " firmware " + std::to_string(vers) + " numbers property " +
                           name(p) + " differently from puck 11; flash all four pucks to one version";
        } else {
            first = t;
        }
        report.version[d] = vers;
        has_strain[d] = d != kSpreadDigit && (role & kRoleStrainGauge) != 0;
        report.strain[d] = has_strain[d];
        if (d != kSpreadDigit && cfg.require_strain_gauges && !has_strain[d])
            return puck_name(id) + " ROLE " + std::to_string(role) +
                   " has no strain-gauge option (0x0800); this hand cannot measure fingertip torque "
                   "(set require_strain_gauges = false to run without)";
        has_secondary[d] = d != kSpreadDigit && cfg.use_secondary_encoders;
    }
    table = first;
    return "";
}

std::string Hand::Impl::set_groups() {
    std::string err;
    sg_group = cfg.finger_group > 0 ? cfg.finger_group : kGroupHand;
    for (int d = 0; d < kDigits; ++d) {
        const std::uint32_t to = directed_id(kHostId, kFirstHandId + d);
        if (!send_or_note(encode_set(to, (*table)[Prop::GRPA], kGroupAll, 4), err) ||
            !send_or_note(encode_set(to, (*table)[Prop::GRPC], kGroupHand, 4), err))
            return "setting groups: " + err;
        if (d != kSpreadDigit && cfg.finger_group > 0 &&
            !send_or_note(encode_set(to, (*table)[Prop::GRPB], cfg.finger_group, 4), err))
            return "setting groups: " + err;
        // A SET has no acknowledgement: read back (also keeps the puck's receive buffer short).
        std::int32_t v = -1;
        if (!get(kFirstHandId + d, (*table)[Prop::GRPC], v, cfg.get_timeout) || v != kGroupHand)
            return puck_name(kFirstHandId + d) + " did not take GRPC = 5 (read back " + std::to_string(v) + ")";
        if (d != kSpreadDigit && cfg.finger_group > 0 &&
            (!get(kFirstHandId + d, (*table)[Prop::GRPB], v, cfg.get_timeout) || v != cfg.finger_group))
            return puck_name(kFirstHandId + d) + " did not take GRPB = " + std::to_string(cfg.finger_group);
    }
    return "";
}

std::string Hand::Impl::home() {
    std::string err;
    const std::int32_t hi = static_cast<std::int32_t>(Cmd::kHi);
    for (int pass = 0; pass < 2; ++pass) {  // fingers first, then the spread
        const int d0 = pass == 0 ? 0 : kSpreadDigit, d1 = pass == 0 ? kSpreadDigit : kDigits;
        (pass == 0 ? report.t_hi_fingers : report.t_hi_spread) = bus->now();
        for (int d = d0; d < d1; ++d)
            if (!send_or_note(encode_set(directed_id(kHostId, kFirstHandId + d), (*table)[Prop::CMD], hi, 4), err))
                return "sending HI: " + err;
        // Pucks are deaf for >= 0.5 s after HI (LB3 commit 3e8e196): say nothing for hi_silence.
        wait(cfg.hi_silence);
        const rt::Nanos deadline = bus->now() + (pass == 0 ? cfg.hi_timeout_fingers : cfg.hi_timeout_spread);
        for (;;) {
            bool done = true;
            for (int d = d0; d < d1; ++d) {
                std::int32_t mode = -1;
                if (!get(kFirstHandId + d, (*table)[Prop::MODE], mode, cfg.get_timeout)) {
                    done = false;
                    continue;
                }
                // fingers end HI in MODE 0, the spread in MODE 3 (or 0 with HOLD = 0)
                const bool ok = mode == static_cast<int>(Mode::kIdle) ||
                                (d == kSpreadDigit && mode == static_cast<int>(Mode::kPid));
                if (!ok) done = false;
            }
            if (done) break;
            if (bus->now() >= deadline)
                return std::string(pass == 0 ? "fingers" : "spread") +
                       " did not finish HI (homing) in time; check nothing blocks the hand from opening";
            wait(cfg.hi_poll);
        }
        (pass == 0 ? report.t_fingers_homed : report.t_spread_homed) = bus->now();
    }
    return "";
}

std::string Hand::Impl::begin_streaming() {
    std::string err;
    // Present positions first, so MODE 3 starts with a set-point where each digit already is.
    if (!send_or_note(encode_get(group_id(kHostId, kGroupHand), (*table)[Prop::P]), err)) return err;
    bool have[kDigits] = {};
    const rt::Nanos until = bus->now() + cfg.get_timeout;
    can::Frame f;
    while (bus->now() < until && !(have[0] && have[1] && have[2] && have[3])) {
        if (bus->receive(f, until - bus->now()) != can::RxStatus::kFrame) continue;
        PositionReply p{};
        if (decode_position_reply(f, p) != DecodeStatus::kOk) continue;
        const int d = digit_of(p.from);
        if (d < 0) continue;
        have[d] = true;
        read[d].motor_counts = p.motor;
        read[d].secondary_counts = p.secondary;
        read[d].angle = (p.has_secondary && cfg.use_secondary_encoders)
                            ? counts_to_rad(p.secondary, kSecondaryCountsPerRad)
                            : counts_to_rad(p.motor, counts_per_rad(d));
        if (d != kSpreadDigit && cfg.use_secondary_encoders && !p.has_secondary) has_secondary[d] = false;
    }
    for (int d = 0; d < kDigits; ++d)
        if (!have[d]) return puck_name(kFirstHandId + d) + " did not answer the group GET P";
    for (int d = 0; d < kDigits; ++d) {
        const std::uint32_t to = directed_id(kHostId, kFirstHandId + d);
        target_counts[d] = read[d].motor_counts;
        read[d].target = counts_to_rad(read[d].motor_counts, counts_per_rad(d));
        if (!send_or_note(encode_set(to, (*table)[Prop::MODE], static_cast<int>(Mode::kPid), 4), err) ||
            !send_or_note(encode_set(to, (*table)[Prop::P], target_counts[d], 6), err))
            return "entering position streaming: " + err;
        std::int32_t mode = -1;
        if (!get(kFirstHandId + d, (*table)[Prop::MODE], mode, cfg.get_timeout) || mode != static_cast<int>(Mode::kPid))
            return puck_name(kFirstHandId + d) + " did not enter MODE 3 (PID), reads " + std::to_string(mode);
    }
    return "";
}

std::string Hand::Impl::run_startup() {
    if (started) return "the hand is already started";
    if (!cfg.can_log_path.empty() && !log) {
        std::string err;
        log = can::LogWriter::open(cfg.can_log_path, cfg.can_log_interface, &err);
        if (!log) return err;
        if (cfg.can_log_max_bytes > 0) log->rotate_at(cfg.can_log_max_bytes, cfg.can_log_path);
        logged = std::make_unique<can::LoggedBus>(raw, *log);
        bus = logged.get();
    }
    if (const std::string b = bus_problem(); !b.empty()) return "before start-up: " + b;
    report.t_begin = bus->now();
    std::string err = enumerate();
    if (err.empty()) err = wake();
    if (err.empty()) err = check_firmware();
    if (err.empty()) err = set_groups();
    if (err.empty()) err = home();
    if (err.empty()) err = begin_streaming();
    if (!err.empty()) return "BarrettHand start-up failed: " + err;
    can::Frame f;
    while (bus->receive(f, 0) == can::RxStatus::kFrame) {}  // drop set-up leftovers
    report.t_streaming = bus->now();
    for (int d = 0; d < kDigits; ++d) pos_time[d] = sg_time[d] = report.t_streaming;
    started = true;
    state = HandState::kStreaming;
    return "";
}

}  // namespace teleop::barrett
