// Receive buffer for 16-byte frames arriving in arbitrary pieces: a reply split over two IN
// packets, two replies merged in one, stray bytes, a frame cut off by a fault. Unlike
// libnifalcon's parser (fact sheet §3, §10) it hunts for '<' and rejects a candidate at the
// first byte that cannot belong to a frame, so one stray byte costs one frame at most.
#pragma once

#include <cstddef>
#include <cstdint>

#include "drivers/falcon/codec.hpp"

namespace teleop::falcon {

struct FrameBufferCounters {
    std::uint64_t frames = 0;            // complete, valid frames handed out
    std::uint64_t discarded_bytes = 0;   // bytes skipped while resynchronising
    std::uint64_t rejected_candidates = 0;  // '<' that did not start a valid frame
    std::uint64_t overflow_bytes = 0;    // oldest bytes dropped because the buffer was full
};

class FrameBuffer {
public:
    using PrefixCheck = std::size_t (*)(const std::uint8_t*, std::size_t) noexcept;
    static constexpr std::size_t kCapacity = 512;

    explicit FrameBuffer(PrefixCheck check = valid_reply_prefix) noexcept : check_(check) {}

    void push(const std::uint8_t* data, std::size_t n) noexcept;
    // Next complete valid frame, if any. Bytes of a trailing partial frame are kept.
    bool pop(Frame& out) noexcept;
    void clear() noexcept { len_ = 0; }
    std::size_t pending() const noexcept { return len_; }
    const FrameBufferCounters& counters() const noexcept { return counters_; }

private:
    void drop_front(std::size_t n) noexcept;
    PrefixCheck check_;
    std::uint8_t buf_[kCapacity] = {};
    std::size_t len_ = 0;
    FrameBufferCounters counters_;
};

}  // namespace teleop::falcon
