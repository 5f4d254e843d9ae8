// The 1 kHz CAN loop. Fixed two-tick schedule (docs/can-schedule.md), worst-case stuffing:
//   even tick: group GET P (65) + 4 position replies (115·3 + 85) + SET P F1 (115)       = 610 µs
//   odd tick:  finger-group GET SG (65) + 3 SG replies (95·3) + SET P F2, F3, spread (345) = 695 µs
// so positions and strains are at most 2 ms old and every set-point goes out at 500 Hz.
#include "drivers/barrett/hand_impl.hpp"

#include <cmath>
#include <cstdio>
#include <utility>

namespace teleop::barrett {

const char* digit_name(int d) noexcept {
    static const char* const kNames[] = {"F1", "F2", "F3", "spread"};
    return (d >= 0 && d < kDigits) ? kNames[d] : "?";
}

const char* to_string(HandState s) noexcept {
    switch (s) {
        case HandState::kOff: return "off";
        case HandState::kStreaming: return "streaming";
        case HandState::kHold: return "hold";
        case HandState::kIdle: return "idle";
        case HandState::kFault: return "fault";
    }
    return "?";
}

const char* to_string(DigitFault f) noexcept {
    switch (f) {
        case DigitFault::kNone: return "none";
        case DigitFault::kMissedReplies: return "puck stopped answering";
        case DigitFault::kBusOff: return "CAN bus-off";
        case DigitFault::kBusDown: return "CAN interface down";
    }
    return "?";
}

Hand::Impl::Impl(can::Bus& b, HandConfig c) : raw(b), cfg(std::move(c)), bus(&b) {}

Hand::Hand(can::Bus& bus, HandConfig cfg) : impl_(std::make_unique<Impl>(bus, std::move(cfg))) {}
Hand::~Hand() = default;

std::string Hand::start() { return impl_->run_startup(); }

const DigitReading& Hand::digit(int d) const noexcept {
    return impl_->read[(d >= 0 && d < kDigits) ? d : 0];
}
HandState Hand::state() const noexcept { return impl_->state; }
const char* Hand::fault_reason() const noexcept { return impl_->reason; }
const HandCounters& Hand::counters() const noexcept { return impl_->counters; }
const StartupReport& Hand::startup() const noexcept { return impl_->report; }

void Hand::flush_log() noexcept {
    if (impl_->log) {
        impl_->log->flush();
        impl_->counters.log_dropped = impl_->log->dropped();
        impl_->counters.log_write_errno = impl_->log->write_error();
        impl_->counters.log_pending_bytes = impl_->log->pending_bytes();
    }
}

void Hand::set_target(int d, double rad) noexcept {
    Impl& m = *impl_;
    if (d < 0 || d >= kDigits || !(rad == rad)) return;
    if (m.state != HandState::kStreaming) return;  // hold, idle and fault ignore new targets
    const double hi = d == kSpreadDigit ? kSpreadMax : kInnerMax;
    if (rad < 0.0) rad = 0.0;
    if (rad > hi) rad = hi;
    m.read[d].target = rad;
    m.target_counts[d] = rad_to_counts(rad, m.counts_per_rad(d));
}

void Hand::Impl::enter_hold() noexcept {
    for (int d = 0; d < kDigits; ++d) {
        target_counts[d] = read[d].motor_counts;
        read[d].target = counts_to_rad(read[d].motor_counts, counts_per_rad(d));
    }
}

void Hand::hold() noexcept {
    Impl& m = *impl_;
    if (m.state == HandState::kStreaming || m.state == HandState::kIdle) {
        m.enter_hold();
        m.state = HandState::kHold;
    }
}

void Hand::idle() noexcept {
    Impl& m = *impl_;
    if (m.state == HandState::kStreaming || m.state == HandState::kHold) m.state = HandState::kIdle;
}

void Hand::resume() noexcept {
    Impl& m = *impl_;
    if (m.state != HandState::kHold && m.state != HandState::kIdle) return;
    for (int d = 0; d < kDigits; ++d) m.need_pid[d] = m.state == HandState::kIdle;
    m.enter_hold();  // targets = measured positions
    m.state = HandState::kStreaming;
}

void Hand::Impl::set_reason(const char* what, int d) noexcept {
    if (reason[0] != '\0') return;  // keep the first cause
    if (d >= 0)
        std::snprintf(reason, sizeof reason, "%s %s (puck %d)", digit_name(d), what, kFirstHandId + d);
    else
        std::snprintf(reason, sizeof reason, "%s", what);
}

void Hand::Impl::fault_digit(int d, DigitFault why) noexcept {
    if (read[d].fault != DigitFault::kNone) return;
    read[d].fault = why;
    ++counters.faults;
    if (why == DigitFault::kMissedReplies) set_reason("stopped answering: consecutive replies missing; puck set idle, others hold", d);
    if (state != HandState::kFault) {
        enter_hold();
        state = HandState::kFault;
    }
}

void Hand::Impl::handle(const can::Frame& f, rt::Nanos now) noexcept {
    const IdFields id = split_id(f.id);
    if (f.is_extended() || f.is_remote() || !id.group || id.from == kHostId) {
        ++counters.rx_foreign;
        return;
    }
    const int d = digit_of(id.from);
    if (d < 0) {
        ++counters.rx_unknown_node;
        return;
    }
    if (id.to == kGroupPosition) {
        PositionReply p{};
        const DecodeStatus s = decode_position_reply(f, p);
        if (s != DecodeStatus::kOk) {
            ++(s == DecodeStatus::kBadDlc ? counters.rx_bad_dlc : counters.rx_garbage);
            return;
        }
        if (!expect_pos[d] || (d != kSpreadDigit && has_secondary[d] && !p.has_secondary)) {
            ++(expect_pos[d] ? counters.rx_bad_dlc : counters.rx_unexpected);
            return;
        }
        expect_pos[d] = false;
        got_reply[d] = true;
        ++counters.position_replies;
        DigitReading& r = read[d];
        const double before = r.angle;
        r.motor_counts = p.motor;
        r.secondary_counts = p.secondary;
        if (p.has_secondary && cfg.use_secondary_encoders) {
            r.angle = counts_to_rad(p.secondary, kSecondaryCountsPerRad);
            r.breakaway = breakaway(p.motor, p.secondary, cfg.breakaway_threshold);
        } else {
            r.angle = counts_to_rad(p.motor, counts_per_rad(d));
        }
        if (have_angle[d] && std::abs(r.angle - before) > cfg.position_jump_rad) ++counters.position_jumps[d];
        have_angle[d] = true;
        pos_time[d] = pos_requested;
        return;
    }
    if (id.to != kGroupReply) {
        ++counters.rx_foreign;
        return;
    }
    PropertyReply pr{};
    const DecodeStatus s = decode_property_reply(f, pr);
    if (s != DecodeStatus::kOk) {
        ++(s == DecodeStatus::kBadDlc ? counters.rx_bad_dlc : counters.rx_garbage);
        return;
    }
    if (pr.prop != (*table)[Prop::SG]) {
        ++counters.rx_unknown_property;
        return;
    }
    if (f.dlc != 4) {
        ++counters.rx_bad_dlc;  // SG is a 16-bit property
        return;
    }
    if (!expect_sg[d]) {
        ++counters.rx_unexpected;  // the spread's reply when SG goes to the hand group, or late
        return;
    }
    expect_sg[d] = false;
    got_reply[d] = true;
    ++counters.strain_replies;
    DigitReading& r = read[d];
    if (pr.value < 0 || pr.value > kStrainMax) {
        ++counters.rx_garbage;
        return;
    }
    // A saturated gauge (0 or full scale) repeats itself legitimately: not a freeze.
    const bool saturated = pr.value == 0 || pr.value == kStrainMax;
    strain_same[d] = !saturated && (r.torque_valid || strain_same[d] > 0) && pr.value == r.strain_raw ? strain_same[d] + 1 : 0;
    r.strain_raw = pr.value;
    r.torque = cfg.calibration[d].to_torque(pr.value);
    // A frozen gauge: the value it repeats is not a measurement (counted once per freeze).
    if (strain_same[d] + 1 == cfg.strain_stuck_limit) ++counters.strain_stuck[d];
    r.torque_valid = cfg.strain_stuck_limit <= 0 || strain_same[d] + 1 < cfg.strain_stuck_limit;
    sg_time[d] = sg_requested;
    (void)now;
}

void Hand::Impl::account_misses() noexcept {
    for (int d = 0; d < kDigits; ++d) {
        const bool missed = expect_pos[d] || expect_sg[d];
        expect_pos[d] = expect_sg[d] = false;
        if (missed) {
            ++counters.missed[d];
            ++read[d].consecutive_misses;
            if (cfg.miss_limit > 0 && read[d].consecutive_misses >= static_cast<std::uint32_t>(cfg.miss_limit))
                fault_digit(d, DigitFault::kMissedReplies);
        } else if (got_reply[d]) {
            read[d].consecutive_misses = 0;
        }
        got_reply[d] = false;
    }
}

void Hand::Impl::send_slot(int d) noexcept {
    const std::uint32_t to = directed_id(kHostId, kFirstHandId + d);
    can::Frame f;
    if (read[d].fault == DigitFault::kMissedReplies || state == HandState::kIdle) {
        f = encode_set(to, (*table)[Prop::MODE], static_cast<int>(Mode::kIdle), 4);
    } else if (need_pid[d]) {
        // entering MODE 3 the puck takes its present position as the set-point
        f = encode_set(to, (*table)[Prop::MODE], static_cast<int>(Mode::kPid), 4);
        need_pid[d] = false;
    } else {
        f = encode_set(to, (*table)[Prop::P], target_counts[d], 6);
    }
    if (bus->send(f) != can::TxStatus::kOk) ++counters.tx_failed;
}

void Hand::step(rt::Nanos now) noexcept {
    request(now);
    send_setpoints();
}

void Hand::request(rt::Nanos now) noexcept {
    Impl& m = *impl_;
    m.slots = Impl::Slots::kNone;
    if (!m.started) return;
    ++m.counters.ticks;
    // Drain first, even when the bus is in trouble: SocketCAN reports bus-off and the restart
    // after it as error frames, which only a receive consumes.
    can::Frame f;
    while (m.bus->receive(f, 0) == can::RxStatus::kFrame) m.handle(f, now);
    const can::BusState bs = m.bus->state();
    if (bs == can::BusState::kBusOff || bs == can::BusState::kDown) {
        const DigitFault why = bs == can::BusState::kBusOff ? DigitFault::kBusOff : DigitFault::kBusDown;
        m.set_reason(can::describe(bs), -1);
        for (int d = 0; d < kDigits; ++d) m.fault_digit(d, why);
        for (int d = 0; d < kDigits; ++d) m.expect_pos[d] = m.expect_sg[d] = false;
        // Bus-off: the pucks keep their last set-points (hold). Down: keep offering the held
        // set-points, the first one accepted tells that the interface is back.
        if (bs == can::BusState::kBusOff) return;
        m.down_slot = static_cast<int>(m.tick++ % kDigits);
        m.slots = Impl::Slots::kDown;
        return;
    }
    m.account_misses();
    for (int d = 0; d < kDigits; ++d) {
        m.read[d].position_age = now - m.pos_time[d];
        m.read[d].strain_age = now - m.sg_time[d];
    }
    const bool even = (m.tick++ & 1U) == 0;
    if (even) {
        m.pos_requested = now;
        if (m.bus->send(encode_get(group_id(kHostId, kGroupHand), (*m.table)[Prop::P])) == can::TxStatus::kOk) {
            for (int d = 0; d < kDigits; ++d) m.expect_pos[d] = m.read[d].fault != DigitFault::kMissedReplies;
        } else {
            ++m.counters.tx_failed;
        }
        m.slots = Impl::Slots::kEven;
    } else {
        m.sg_requested = now;
        if (m.bus->send(encode_get(group_id(kHostId, m.sg_group), (*m.table)[Prop::SG])) == can::TxStatus::kOk) {
            for (int d = 0; d < kSpreadDigit; ++d)
                m.expect_sg[d] = m.has_strain[d] && m.read[d].fault != DigitFault::kMissedReplies;
        } else {
            ++m.counters.tx_failed;
        }
        m.slots = Impl::Slots::kOdd;
    }
}

void Hand::send_setpoints() noexcept {
    Impl& m = *impl_;
    switch (m.slots) {
        case Impl::Slots::kNone: break;
        case Impl::Slots::kDown: m.send_slot(m.down_slot); break;
        case Impl::Slots::kEven: m.send_slot(0); break;
        case Impl::Slots::kOdd:
            for (int d = 1; d < kDigits; ++d) m.send_slot(d);
            break;
    }
    m.slots = Impl::Slots::kNone;
}

}  // namespace teleop::barrett
