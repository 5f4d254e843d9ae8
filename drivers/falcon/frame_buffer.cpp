#include "drivers/falcon/frame_buffer.hpp"

#include <cstring>

namespace teleop::falcon {

void FrameBuffer::drop_front(std::size_t n) noexcept {
    if (n >= len_) {
        len_ = 0;
        return;
    }
    std::memmove(buf_, buf_ + n, len_ - n);  // overlapping: memmove, never memcpy (§10)
    len_ -= n;
}

void FrameBuffer::push(const std::uint8_t* data, std::size_t n) noexcept {
    if (data == nullptr || n == 0) return;
    if (n >= kCapacity) {  // keep only the newest bytes
        counters_.overflow_bytes += len_ + (n - kCapacity);
        data += n - kCapacity;
        n = kCapacity;
        len_ = 0;
    } else if (len_ + n > kCapacity) {
        const std::size_t drop = len_ + n - kCapacity;
        counters_.overflow_bytes += drop;
        drop_front(drop);
    }
    std::memcpy(buf_ + len_, data, n);
    len_ += n;
}

bool FrameBuffer::pop(Frame& out) noexcept {
    std::size_t start = 0;
    for (;;) {
        while (start < len_ && buf_[start] != kFrameStart) ++start;
        if (start > 0) {
            counters_.discarded_bytes += start;
            drop_front(start);
            start = 0;
        }
        if (len_ == 0) return false;
        const std::size_t avail = len_ < kFrameSize ? len_ : kFrameSize;
        const std::size_t good = check_(buf_, avail);
        if (good == avail) {
            if (avail < kFrameSize) return false;  // partial but plausible: wait for the rest
            std::memcpy(out.data(), buf_, kFrameSize);
            drop_front(kFrameSize);
            ++counters_.frames;
            return true;
        }
        // This '<' cannot start a frame: skip it and hunt for the next one.
        ++counters_.rejected_candidates;
        start = 1;
    }
}

}  // namespace teleop::falcon
