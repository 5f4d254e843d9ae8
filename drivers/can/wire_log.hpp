// What the emulated bus carried, frame by frame (EmuBus::set_tap): each frame's send, start and end
// time, so a test or a benchmark measures the bus at the device boundary (its load in any 1 ms
// window, how long a frame queued), not through a driver's own counters. Instrumentation: the
// capacity is allocated in the constructor; a full log counts what it could not keep.
#pragma once

#include <cstddef>
#include <vector>

#include "drivers/can/emu_bus.hpp"

namespace teleop::can {

class WireLog final : public WireTap {
public:
    explicit WireLog(std::size_t capacity) { records_.reserve(capacity); }

    void on_wire(const WireRecord& r) noexcept override {
        if (records_.size() < records_.capacity())
            records_.push_back(r);
        else
            ++lost_;
    }
    void clear() noexcept {
        records_.clear();
        lost_ = 0;
    }

    std::size_t size() const noexcept { return records_.size(); }
    const WireRecord& operator[](std::size_t i) const noexcept { return records_[i]; }
    std::size_t lost() const noexcept { return lost_; }

    // The most wire time any window [x, x + width) holds, over every x: a sliding window, not one
    // aligned to the ticks (the busiest window may start in the middle of one).
    rt::Nanos worst_window(rt::Nanos width) const noexcept;
    // Wire time within [a, b).
    rt::Nanos busy_in(rt::Nanos a, rt::Nanos b) const noexcept;

private:
    std::vector<WireRecord> records_;  // in start order: one frame on the wire at a time
    std::size_t lost_ = 0;
};

}  // namespace teleop::can
