#include "ipc/link/memory_link.hpp"

#include <cstring>

namespace teleop::link {

MemoryLink::MemoryLink(std::uint64_t seed, PeerAddr addr_a, PeerAddr addr_b, std::size_t capacity)
    : rng_(seed), addr_{addr_a, addr_b}, slots_(capacity), a_(*this, true), b_(*this, false) {}

double MemoryLink::uniform() noexcept {
    return static_cast<double>(rng_() >> 11) * 0x1.0p-53;  // same sequence on every libstdc++
}

std::size_t MemoryLink::in_flight() const noexcept {
    std::size_t n = 0;
    for (const Slot& s : slots_) n += s.used ? 1 : 0;
    return n;
}

bool MemoryLink::enqueue(bool to_b, const std::uint8_t* data, std::size_t len, const PeerAddr& from,
                         rt::Nanos at, Direction* dir) noexcept {
    if (len > kMaxDatagram) len = kMaxDatagram;
    for (std::size_t i = 0; i < slots_.size(); ++i) {
        Slot& s = slots_[i];
        if (s.used) continue;
        if (i + 1 > used_end_) used_end_ = i + 1;
        s.used = true;
        s.to_b = to_b;
        s.at = at;
        s.order = order_++;
        s.len = len;
        s.from = from;
        std::memcpy(s.data, data, len);
        return true;
    }
    if (dir) ++dir->stats.overflow;  // a full queue drops, as a full socket buffer would
    return false;
}

void MemoryLink::inject(bool to_b, const std::uint8_t* data, std::size_t len, const PeerAddr& from,
                        rt::Nanos delay) noexcept {
    enqueue(to_b, data, len, from, now_ + delay, nullptr);
}

IoStatus MemoryLink::send_from(bool from_a, const std::uint8_t* data, std::size_t len) noexcept {
    Direction& d = dir_[from_a ? 0 : 1];
    const LinkFaults& f = d.faults;
    ++d.stats.sent;
    // Burst state advances once per datagram (Gilbert-Elliott with loss 1 in the bad state).
    if (d.in_burst) d.in_burst = !chance(f.burst_end);
    else d.in_burst = chance(f.burst_start);
    if (d.in_burst) {
        ++d.stats.burst_lost;
        return IoStatus::kOk;
    }
    if (chance(f.loss)) {
        ++d.stats.lost;
        return IoStatus::kOk;
    }
    const PeerAddr& src = addr_[from_a ? 0 : 1];
    rt::Nanos at = now_ + f.delay;
    if (f.jitter > 0) at += static_cast<rt::Nanos>(uniform() * static_cast<double>(f.jitter));
    if (chance(f.reorder)) {
        at += f.reorder_delay;
        ++d.stats.reordered;
    }
    std::uint8_t copy[kMaxDatagram];
    const std::size_t n = len > kMaxDatagram ? kMaxDatagram : len;
    std::memcpy(copy, data, n);
    if (n > 0 && chance(f.corrupt)) {
        const auto bit = static_cast<std::size_t>(uniform() * static_cast<double>(n * 8));
        copy[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
        ++d.stats.corrupted;
    }
    enqueue(from_a, copy, n, src, at, &d);
    if (chance(f.duplicate)) {
        const rt::Nanos extra = f.jitter > 0 ? static_cast<rt::Nanos>(uniform() * static_cast<double>(f.jitter)) : 0;
        if (enqueue(from_a, copy, n, src, at + extra, &d)) ++d.stats.duplicated;
    }
    return IoStatus::kOk;
}

IoStatus MemoryLink::recv_at(bool at_b, std::uint8_t* buf, std::size_t cap, std::size_t* len,
                             PeerAddr* from, rt::Nanos* arrival) noexcept {
    // Only [0, used_end_) can hold datagrams (enqueue takes the first free slot): the scan stays
    // as short as what is in flight, not the whole 1024-slot queue on every poll.
    Slot* best = nullptr;
    for (std::size_t i = 0; i < used_end_; ++i) {
        Slot& s = slots_[i];
        if (!s.used || s.to_b != at_b || s.at > now_) continue;
        if (!best || s.at < best->at || (s.at == best->at && s.order < best->order)) best = &s;
    }
    if (!best) return IoStatus::kEmpty;
    std::memcpy(buf, best->data, best->len < cap ? best->len : cap);
    *len = best->len;
    *from = best->from;
    *arrival = best->at;
    best->used = false;
    while (used_end_ > 0 && !slots_[used_end_ - 1].used) --used_end_;
    ++dir_[at_b ? 0 : 1].stats.delivered;
    return IoStatus::kOk;
}

IoStatus MemoryLink::End::send(const std::uint8_t* data, std::size_t len) noexcept {
    return link_.send_from(is_a_, data, len);
}

IoStatus MemoryLink::End::recv(std::uint8_t* buf, std::size_t cap, std::size_t* len, PeerAddr* from) noexcept {
    return link_.recv_at(!is_a_, buf, cap, len, from, &arrival_);
}

}  // namespace teleop::link
