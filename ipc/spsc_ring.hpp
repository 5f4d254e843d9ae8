// SpscRing<T, N>: bounded, wait-free ring between exactly one producer thread and exactly one
// consumer thread (the shape of the rigtorp SPSCQueue design, written here from its description).
//
// Layout: each of these starts a cache line, so the two threads do not false-share:
//   head_        next index to write; stored by the producer, read by the consumer when it must
//   tail_cache_  the producer's private copy of tail_ (its own line: the consumer's reads of head_
//                never pull it away, and the producer's refreshes never invalidate head_ for it)
//   tail_        next index to read; stored by the consumer, read by the producer when it must
//   head_cache_  the consumer's private copy of head_
//   slots_[N]    inline storage, constructed once; nothing is allocated after construction.
// head_ and tail_ are free-running 64-bit counters (they never wrap in practice: 2^64 items at
// 10^9/s is 584 years); the slot of index i is i & (N-1), so N must be a power of two, and all N
// slots are usable (full is head - tail == N, empty is head == tail).
//
// Memory ordering, and why each choice is enough:
//   * A thread loads its OWN index relaxed. Only that thread ever stores it, so it always reads its
//     own latest value; no other thread's writes need to be made visible by that load.
//   * The producer publishes an item by storing head_ with RELEASE after writing the slot; the
//     consumer loads head_ with ACQUIRE. The slot write therefore happens-before the consumer's
//     read of the slot (no torn or stale item).
//   * The consumer frees a slot by storing tail_ with RELEASE after copying the item out; the
//     producer loads tail_ with ACQUIRE before reusing the slot. The consumer's read therefore
//     happens-before the producer's overwrite (no write-after-read race).
//   * The cached peer index is a plain member touched by one thread only. Both counters only grow,
//     so a cached copy is always <= the real value: the producer may think the ring is fuller than
//     it is and the consumer may think it is emptier than it is, never the reverse. Either way the
//     thread then re-reads the real index (acquire) before giving up, and every slot it touches was
//     covered by the acquire load that produced the cached value. The cache is what saves the
//     cache-line ping-pong: the peer's line is read only when the cached view is exhausted, not on
//     every operation.
//   * size()/empty()/full() load both indices with acquire; from a third thread or while both sides
//     run they are a snapshot that may be stale by the time it returns (they never exceed [0, N]).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>

namespace teleop::ipc {

// A fixed 64 rather than std::hardware_destructive_interference_size: g++ 12 warns (an error
// here) that the latter changes with -mtune, and a ring's layout must not change between two
// translation units or two builds. 64 is the line size of every x86-64 and ARMv8 core we target.
inline constexpr std::size_t kCacheLine = 64;

template <class T, std::size_t N>
class SpscRing {
    static_assert(std::is_trivially_copyable_v<T>, "SpscRing carries trivially copyable items");
    static_assert(N >= 2 && (N & (N - 1)) == 0, "SpscRing capacity must be a power of two >= 2");
    static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "needs lock-free 64-bit atomics");

public:
    SpscRing() = default;
    SpscRing(const SpscRing&) = delete;
    SpscRing& operator=(const SpscRing&) = delete;

    static constexpr std::size_t capacity() noexcept { return N; }

    // Producer side. False when the ring is full (the item is not stored).
    bool try_push(const T& item) noexcept {
        const std::uint64_t head = head_.load(std::memory_order_relaxed);
        if (head - tail_cache_ == N) {
            tail_cache_ = tail_.load(std::memory_order_acquire);
            if (head - tail_cache_ == N) return false;
        }
        slots_[head & kMask] = item;
        head_.store(head + 1, std::memory_order_release);
        return true;
    }

    // Producer side, a batch: stores up to n items (as many as fit) and publishes them with one
    // release store of head_, so a streaming producer hands the consumer whole cache lines of
    // items instead of one index update per item. Returns how many were stored (0 when full).
    std::size_t try_push_n(const T* items, std::size_t n) noexcept {
        const std::uint64_t head = head_.load(std::memory_order_relaxed);
        std::uint64_t room = N - (head - tail_cache_);
        if (room < n) {
            tail_cache_ = tail_.load(std::memory_order_acquire);
            room = N - (head - tail_cache_);
        }
        const std::size_t k = n < room ? n : static_cast<std::size_t>(room);
        copy_in(items, head & kMask, k);
        if (k != 0) head_.store(head + k, std::memory_order_release);
        return k;
    }

    // Consumer side, a batch: takes what is available (one acquire of head_ at most) up to max
    // items and frees them with one release store of tail_. Returns how many (0 when empty).
    std::size_t try_pop_n(T* out, std::size_t max) noexcept {
        const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
        if (head_cache_ - tail < max) head_cache_ = head_.load(std::memory_order_acquire);
        const std::uint64_t avail = head_cache_ - tail;
        const std::size_t k = max < avail ? max : static_cast<std::size_t>(avail);
        copy_out(out, tail & kMask, k);
        if (k != 0) tail_.store(tail + k, std::memory_order_release);
        return k;
    }

    // Consumer side: hands every available item to f(const T&) in order, in place (no copy out),
    // then frees them all with one release store; returns how many. f must not touch the ring.
    template <class F>
    std::size_t consume_all(F&& f) noexcept(noexcept(f(std::declval<const T&>()))) {
        const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
        head_cache_ = head_.load(std::memory_order_acquire);
        const std::uint64_t head = head_cache_;
        for (std::uint64_t i = tail; i != head; ++i) f(static_cast<const T&>(slots_[i & kMask]));
        if (head != tail) tail_.store(head, std::memory_order_release);
        return static_cast<std::size_t>(head - tail);
    }

    // Consumer side. False when the ring is empty (out is untouched).
    bool try_pop(T& out) noexcept {
        const T* item = front();
        if (item == nullptr) return false;
        out = *item;
        pop();
        return true;
    }

    // Consumer side: the oldest item, or nullptr when empty. Valid until pop().
    const T* front() noexcept {
        const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
        if (tail == head_cache_) {
            head_cache_ = head_.load(std::memory_order_acquire);
            if (tail == head_cache_) return nullptr;
        }
        return &slots_[tail & kMask];
    }

    // Consumer side: drops the item front() returned. Precondition: front() returned non-null.
    void pop() noexcept {
        const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
        tail_.store(tail + 1, std::memory_order_release);
    }

    std::size_t size() const noexcept {
        // tail first: head only grows, so head - tail cannot come out negative.
        const std::uint64_t tail = tail_.load(std::memory_order_acquire);
        const std::uint64_t head = head_.load(std::memory_order_acquire);
        const std::uint64_t n = head - tail;
        return static_cast<std::size_t>(n > N ? N : n);
    }
    bool empty() const noexcept { return size() == 0; }
    bool full() const noexcept { return size() == N; }

private:
    static constexpr std::uint64_t kMask = N - 1;

    // k items between a flat array and the slots from `first` on, in at most two contiguous runs
    // (the second after the wrap), so they are copied as blocks.
    static std::size_t first_run(std::uint64_t first, std::size_t k) noexcept {
        const std::size_t to_end = static_cast<std::size_t>(N - first);
        return to_end < k ? to_end : k;
    }
    void copy_in(const T* in, std::uint64_t first, std::size_t k) noexcept {
        const std::size_t run = first_run(first, k);
        std::copy(in, in + run, slots_ + first);
        std::copy(in + run, in + k, slots_);
    }
    void copy_out(T* out, std::uint64_t first, std::size_t k) const noexcept {
        const std::size_t run = first_run(first, k);
        std::copy(slots_ + first, slots_ + first + run, out);
        std::copy(slots_, slots_ + (k - run), out + run);
    }

    alignas(kCacheLine) std::atomic<std::uint64_t> head_{0};
    alignas(kCacheLine) std::uint64_t tail_cache_ = 0;  // producer's view of tail_
    alignas(kCacheLine) std::atomic<std::uint64_t> tail_{0};
    alignas(kCacheLine) std::uint64_t head_cache_ = 0;  // consumer's view of head_
    alignas(kCacheLine) T slots_[N]{};
    // Keeps whatever follows this object off the last slot's cache line.
    alignas(kCacheLine) char tail_pad_[kCacheLine]{};
};

}  // namespace teleop::ipc
