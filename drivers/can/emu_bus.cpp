#include "drivers/can/emu_bus.hpp"

namespace teleop::can {

EmuBus::EmuBus() : EmuBus(Config{}) {}

EmuBus::EmuBus(Config cfg)
    : cfg_(cfg), bit_ns_(rt::kSecond / (cfg.bitrate > 0 ? cfg.bitrate : 1'000'000)),
      rng_(cfg.seed ^ 0x9E3779B97F4A7C15ULL) {}

int EmuBus::attach(EmuNode& node) noexcept {
    if (n_ports_ >= kMaxPorts) return -1;
    ports_[n_ports_].node = &node;
    return n_ports_++;
}

TxStatus EmuBus::transmit(int port, const Frame& f, rt::Nanos ready_at) noexcept {
    if (port < 0 || port >= n_ports_) return TxStatus::kError;
    Port& p = ports_[port];
    if (p.off) {
        ++stats_.tx_rejected_bus_off;
        return TxStatus::kBusOff;
    }
    if (p.count == kTxQueue) {
        ++stats_.tx_queue_full;
        return TxStatus::kQueueFull;
    }
    Frame copy = f;
    if (copy.dlc > 8) copy.dlc = 8;
    p.q[(p.head + p.count) % kTxQueue] = Queued{copy, ready_at < now_ ? now_ : ready_at};
    ++p.count;
    return TxStatus::kOk;
}

void EmuBus::set_timer(int port, rt::Nanos at) noexcept {
    if (port < 0 || port >= n_ports_) return;
    ports_[port].timer = at < now_ ? now_ : at;
}

bool EmuBus::add_fault(const FaultRule& r) noexcept {
    if (n_faults_ >= kMaxFaults) return false;
    faults_[n_faults_] = r;
    faults_[n_faults_].applied = 0;
    ++n_faults_;
    return true;
}

void EmuBus::set_bus_off(int port, bool off) noexcept {
    if (port < 0 || port >= n_ports_) return;
    ports_[port].off = off;
    if (off) ports_[port].count = 0;  // a bus-off controller loses its transmit queue
}

bool EmuBus::bus_off(int port) const noexcept {
    return port >= 0 && port < n_ports_ && ports_[port].off;
}

int EmuBus::pending_tx(int port) const noexcept {
    return (port >= 0 && port < n_ports_) ? ports_[port].count : 0;
}

double EmuBus::uniform() noexcept {
    // splitmix64: small, seeded, reproducible
    std::uint64_t z = (rng_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0);
}

bool EmuBus::fires(FaultRule& r, const Frame& f) noexcept {
    if ((f.id & r.mask) != (r.id & r.mask)) return false;
    if (r.max_count != 0 && r.applied >= r.max_count) return false;
    if (r.probability < 1.0 && uniform() >= r.probability) return false;
    ++r.applied;
    return true;
}

rt::Nanos EmuBus::next_event_time() const noexcept {
    rt::Nanos next = busy_ ? wire_end_ : kNever;
    for (int i = 0; i < n_delayed_; ++i)
        if (delayed_[i].at < next) next = delayed_[i].at;
    for (int i = 0; i < n_ports_; ++i) {
        const Port& p = ports_[i];
        if (p.timer < next) next = p.timer;
        if (!busy_ && p.count > 0) {
            rt::Nanos r = p.q[p.head].ready_at;
            if (r < now_) r = now_;
            if (r < next) next = r;
        }
    }
    return next;
}

void EmuBus::deliver(const Frame& f, int from, rt::Nanos at) noexcept {
    for (int i = 0; i < n_ports_; ++i)
        if (i != from && !ports_[i].off) ports_[i].node->on_frame(f, at);
}

bool EmuBus::start_transmission() noexcept {
    for (;;) {
        int winner = -1;
        for (int i = 0; i < n_ports_; ++i) {
            const Port& p = ports_[i];
            if (p.off || p.count == 0 || p.q[p.head].ready_at > now_) continue;
            // Arbitration: the lower identifier wins (dominant zeros); the port index breaks a
            // tie, which a real bus would turn into an error.
            if (winner < 0 || p.q[p.head].f.id < ports_[winner].q[ports_[winner].head].f.id)
                winner = i;
        }
        if (winner < 0) return false;
        Port& p = ports_[winner];
        const Frame f = p.q[p.head].f;
        const rt::Nanos ready_at = p.q[p.head].ready_at;
        p.head = (p.head + 1) % kTxQueue;
        --p.count;
        bool drop = false;
        for (int i = 0; i < n_faults_; ++i)
            if (faults_[i].kind == FaultRule::Kind::kDrop && fires(faults_[i], f)) drop = true;
        if (drop) {
            ++stats_.dropped;
            continue;
        }
        const int worst = frame_bits_worst_case(f);
        const int exact = frame_bits_exact(f);
        const int bits = cfg_.worst_case_stuffing ? worst : exact;
        stats_.worst_case_bits += static_cast<std::uint64_t>(worst);
        stats_.exact_bits += static_cast<std::uint64_t>(exact);
        stats_.bits += static_cast<std::uint64_t>(bits);
        ++stats_.frames;
        busy_ = true;
        wire_ = f;
        wire_from_ = winner;
        wire_start_ = now_;
        wire_end_ = now_ + bits * bit_ns_;
        if (tap_ != nullptr) tap_->on_wire(WireRecord{f, winner, ready_at, wire_start_, wire_end_});
        return true;
    }
}

void EmuBus::finish_transmission() noexcept {
    busy_ = false;
    busy_done_ += wire_end_ - wire_start_;
    Frame f = wire_;
    const int from = wire_from_;
    rt::Nanos delay = 0;
    for (int i = 0; i < n_faults_; ++i) {
        FaultRule& r = faults_[i];
        if (r.kind == FaultRule::Kind::kCorrupt && fires(r, f)) {
            ++stats_.corrupted;
            if (f.dlc == 0) {
                f.dlc = static_cast<std::uint8_t>(1 + uniform() * 8) & 0xFU;
                if (f.dlc > 8) f.dlc = 8;
            } else {
                const int bit = static_cast<int>(uniform() * 8.0 * f.dlc);
                f.data[bit / 8] = static_cast<std::uint8_t>(f.data[bit / 8] ^ (1U << (bit % 8)));
            }
        } else if (r.kind == FaultRule::Kind::kDelay && fires(r, f)) {
            delay += r.delay;
        } else if (r.kind == FaultRule::Kind::kDuplicate && fires(r, f)) {
            // An ACK or CRC error on the sender's side: the frame goes out again.
            Port& p = ports_[from];
            if (!p.off && p.count < kTxQueue) {
                p.head = (p.head + kTxQueue - 1) % kTxQueue;
                p.q[p.head] = Queued{wire_, now_};
                ++p.count;
                ++stats_.duplicated;
            }
        }
    }
    if (delay > 0) {
        if (n_delayed_ < kDelayPool) {
            delayed_[n_delayed_++] = Delayed{f, from, now_ + delay};
            ++stats_.delayed;
        } else {
            ++stats_.delay_pool_full;
        }
        return;
    }
    deliver(f, from, now_);
}

void EmuBus::advance_to(rt::Nanos t) noexcept {
    for (;;) {
        const rt::Nanos next = next_event_time();
        if (next > t) break;
        if (next > now_) now_ = next;
        if (busy_ && wire_end_ <= now_) {
            finish_transmission();
            continue;
        }
        bool did = false;
        for (int i = 0; i < n_delayed_;) {
            if (delayed_[i].at <= now_) {
                const Delayed d = delayed_[i];
                delayed_[i] = delayed_[--n_delayed_];
                deliver(d.f, d.from, now_);
                did = true;
            } else {
                ++i;
            }
        }
        if (did) continue;
        for (int i = 0; i < n_ports_; ++i) {
            if (ports_[i].timer <= now_) {
                ports_[i].timer = kNever;
                ports_[i].node->on_timer(now_);
                did = true;
            }
        }
        if (did) continue;
        if (!busy_ && !start_transmission()) {
            // Nothing could start (all heads dropped); loop re-evaluates.
            if (next_event_time() <= now_) continue;
        }
    }
    if (t > now_) now_ = t;
}

rt::Nanos EmuBus::busy_until(rt::Nanos t) const noexcept {
    rt::Nanos b = busy_done_;
    if (busy_ && t > wire_start_) b += (t < wire_end_ ? t : wire_end_) - wire_start_;
    return b;
}

}  // namespace teleop::can
