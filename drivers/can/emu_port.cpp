#include "drivers/can/emu_port.hpp"

namespace teleop::can {

EmuPort::EmuPort(EmuBus& bus) : bus_(bus), port_(bus.attach(*this)) {}

bool EmuPort::add_filter(std::uint32_t want, std::uint32_t mask, bool inverted) noexcept {
    if (n_filters_ >= kMaxFilters) return false;
    filters_[n_filters_++] = Filter{want, mask, inverted};
    return true;
}

bool EmuPort::accepts(const Frame& f) const noexcept {
    if (n_filters_ == 0) return true;
    for (int i = 0; i < n_filters_; ++i) {
        const bool match = (f.id & filters_[i].mask) == (filters_[i].want & filters_[i].mask);
        if (match != filters_[i].inverted) return true;
    }
    return false;
}

void EmuPort::on_frame(const Frame& f, rt::Nanos) noexcept {
    if (down_ || state_ == BusState::kBusOff) return;
    if (!accepts(f)) {
        ++counters_.rx_filtered;
        return;
    }
    if (count_ == kRxQueue) {
        ++counters_.rx_overflow;
        return;
    }
    rx_[(head_ + count_) % kRxQueue] = f;
    ++count_;
}

TxStatus EmuPort::send(const Frame& f) noexcept {
    if (down_) {
        ++counters_.tx_errors;
        return TxStatus::kDown;
    }
    if (port_ < 0) return TxStatus::kError;
    if (f.dlc > 8) {
        ++counters_.tx_errors;
        return TxStatus::kError;
    }
    const TxStatus s = bus_.transmit(port_, f, bus_.now());
    switch (s) {
        case TxStatus::kOk:
            ++counters_.tx_frames;
            if (state_ == BusState::kRestarted) state_ = BusState::kActive;
            break;
        case TxStatus::kQueueFull: ++counters_.tx_queue_full; break;
        default: ++counters_.tx_errors; break;
    }
    return s;
}

RxStatus EmuPort::receive(Frame& f, rt::Nanos timeout) noexcept {
    if (down_) return RxStatus::kDown;
    const rt::Nanos deadline = bus_.now() + (timeout > 0 ? timeout : 0);
    while (count_ == 0 && state_ != BusState::kBusOff) {
        const rt::Nanos next = bus_.next_event_time();
        if (next > deadline) {
            if (bus_.now() < deadline) bus_.advance_to(deadline);
            break;
        }
        bus_.advance_to(next);
    }
    if (state_ == BusState::kBusOff) return RxStatus::kBusOff;
    if (count_ == 0) return RxStatus::kTimeout;
    f = rx_[head_];
    head_ = (head_ + 1) % kRxQueue;
    --count_;
    ++counters_.rx_frames;
    return RxStatus::kFrame;
}

BusState EmuPort::state() const noexcept { return down_ ? BusState::kDown : state_; }

void EmuPort::set_bus_off() noexcept {
    if (state_ != BusState::kBusOff) ++counters_.bus_off_events;
    state_ = BusState::kBusOff;
    count_ = 0;
    bus_.set_bus_off(port_, true);
}

void EmuPort::restart() noexcept {
    if (state_ != BusState::kBusOff) return;
    bus_.set_bus_off(port_, false);
    state_ = BusState::kRestarted;
    ++counters_.restarts;
}

}  // namespace teleop::can
