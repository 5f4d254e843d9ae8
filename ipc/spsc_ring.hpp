// SpscRing<T, N>: bounded, wait-free ring between exactly one producer thread and exactly one
// consumer thread (the shape of the rigtorp SPSCQueue design, written here from its description).
//
// Layout: four 64-byte lines of indices, then the slots (docs/ipc.md, "SpscRing"):
//   head_                  next index to write; stored by the producer after every item, read by
//                          the consumer only when its cached view runs out
//   head_own_, tail_cache_ the producer's own line: its index (so it never reads head_ back from
//                          a line the consumer may hold) and its copy of tail_
//   tail_                  slots below it are free; stored by the consumer once per run of
//                          free_batch() items (see pop()), read by the producer only when its
//                          cached view says full
//   taken_, head_cache_    the consumer's own line: next index to take (atomic only because
//                          size() may read it from any thread) and its copy of head_
//   slots_[N]              inline storage, constructed once; nothing is allocated after that.
// The indices are free-running 64-bit counters (2^64 items at 10^9/s is 584 years); the slot of
// index i is i & (N-1), so N must be a power of two, and all N slots are usable.
// tail_ <= taken_ <= head_ <= head_own_ at all times, and taken_ - tail_ < free_batch().
//
// Memory ordering, and why each choice is enough:
//   * A thread's own index (head_own_, taken_) lives on its own line and only that thread stores
//     it, so it reads its own latest value with a plain or relaxed load (taken_ is atomic because
//     size() reads it too; the release store is for size()).
//   * The producer publishes an item by storing head_ with RELEASE after writing the slot, on every
//     push: a consumer waiting for a lone item sees it as soon as the push returns. The consumer
//     loads head_ with ACQUIRE, so the slot write happens-before its read of the slot.
//   * The consumer frees slots by storing tail_ with RELEASE after it has read them; the producer
//     loads tail_ with ACQUIRE before reusing a slot, so every read of a slot happens-before its
//     overwrite. Freeing late is safe: a smaller tail_ only makes the producer see the ring
//     fuller than it is (it refuses, it never overwrites). Freeing late is bounded: the consumer
//     stores tail_ when a run of free_batch() slots is complete and whenever it takes the last item
//     its view holds, so a consumer that finds the ring empty has freed every slot it took.
//   * The cached peer indices are plain members touched by one thread only. The counters only
//     grow, so a cached copy is <= the real value: the producer may think the ring fuller than it
//     is, the consumer emptier, never the reverse; either re-reads the real index (acquire) before
//     giving up, and every slot it touches is covered by the acquire load behind its cached value.
//   * size() loads taken_ (acquire, pairing with the consumer's release store, which follows its
//     acquire of a head_ at least as large) and then head_: the difference cannot go negative.
//     From a third thread or while both sides run it is a snapshot, stale by the time it returns.
#pragma once

#include <algorithm>
#include <atomic>
#include <bit>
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
    // The consumer frees slots in runs of this many (a cache line of items, at most N/8; 1 for
    // items larger than 32 bytes): see pop().
    static constexpr std::size_t free_batch() noexcept { return kFreeBatch; }

    // Producer side. False when the ring is full (the item is not stored). Publishes at once:
    // a consumer waiting for this item can take it as soon as this returns.
    bool try_push(const T& item) noexcept {
        const std::uint64_t head = head_own_;
        if (head - tail_cache_ == N) {
            tail_cache_ = tail_.load(std::memory_order_acquire);
            if (head - tail_cache_ == N) return false;
        }
        slots_[head & kMask] = item;
        head_own_ = head + 1;
        head_.store(head + 1, std::memory_order_release);
        return true;
    }

    // Producer side, a batch: stores up to n items (as many as fit) and publishes them with one
    // release store of head_, so a streaming producer hands the consumer whole cache lines of
    // items instead of one index update per item. Returns how many were stored (0 when full).
    std::size_t try_push_n(const T* items, std::size_t n) noexcept {
        const std::uint64_t head = head_own_;
        std::uint64_t room = N - (head - tail_cache_);
        if (room < n) {
            tail_cache_ = tail_.load(std::memory_order_acquire);
            room = N - (head - tail_cache_);
        }
        const std::size_t k = n < room ? n : static_cast<std::size_t>(room);
        copy_in(items, head & kMask, k);
        if (k != 0) {
            head_own_ = head + k;
            head_.store(head + k, std::memory_order_release);
        }
        return k;
    }

    // Consumer side, a batch: takes what is available (one acquire of head_ at most) up to max
    // items and frees them, with every slot taken before, in one release store of tail_.
    // Returns how many (0 when empty).
    std::size_t try_pop_n(T* out, std::size_t max) noexcept {
        const std::uint64_t taken = taken_.load(std::memory_order_relaxed);
        if (head_cache_ - taken < max) head_cache_ = head_.load(std::memory_order_acquire);
        const std::uint64_t avail = head_cache_ - taken;
        const std::size_t k = max < avail ? max : static_cast<std::size_t>(avail);
        copy_out(out, taken & kMask, k);
        if (k != 0) take_and_free(taken + k);
        return k;
    }

    // Consumer side: hands every available item to f(const T&) in order, in place (no copy out),
    // then frees them all with one release store; returns how many. f must not touch the ring.
    template <class F>
    std::size_t consume_all(F&& f) noexcept(noexcept(f(std::declval<const T&>()))) {
        const std::uint64_t taken = taken_.load(std::memory_order_relaxed);
        head_cache_ = head_.load(std::memory_order_acquire);
        const std::uint64_t head = head_cache_;
        for (std::uint64_t i = taken; i != head; ++i) f(static_cast<const T&>(slots_[i & kMask]));
        if (head != taken) take_and_free(head);
        return static_cast<std::size_t>(head - taken);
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
        const std::uint64_t taken = taken_.load(std::memory_order_relaxed);
        if (taken == head_cache_) {
            head_cache_ = head_.load(std::memory_order_acquire);
            if (taken == head_cache_) return nullptr;
        }
        return &slots_[taken & kMask];
    }

    // Consumer side: drops the item front() returned. Precondition: front() returned non-null.
    // The slot is freed (tail_ stored) once a run of free_batch() slots is complete, or at once
    // when this was the last item the consumer's cached view of head_ holds, i.e. before it can
    // find the ring empty: so a consumer that drains the ring has freed every slot by the time
    // try_pop says empty, and one mid-drain holds back fewer than free_batch() slots.
    void pop() noexcept {
        const std::uint64_t taken = taken_.load(std::memory_order_relaxed) + 1;
        taken_.store(taken, std::memory_order_release);
        if ((taken & (kFreeBatch - 1)) == 0 || taken == head_cache_) tail_.store(taken, std::memory_order_release);
    }

    // Items published and not yet taken by the consumer (exact from either side's own thread).
    std::size_t size() const noexcept {
        // taken_ first: it never passes head_ and head_ only grows, so the difference cannot
        // come out negative (the release store of taken_ follows the consumer's acquire of a
        // head_ at least that large).
        const std::uint64_t taken = taken_.load(std::memory_order_acquire);
        const std::uint64_t head = head_.load(std::memory_order_acquire);
        const std::uint64_t n = head - taken;
        return static_cast<std::size_t>(n > N ? N : n);
    }
    bool empty() const noexcept { return size() == 0; }
    // N items not yet taken. A push can also be refused while the consumer, mid-drain, holds
    // taken slots it has not freed yet (fewer than free_batch()).
    bool full() const noexcept { return size() == N; }

private:
    static constexpr std::uint64_t kMask = N - 1;
    static constexpr std::size_t kPerLine = kCacheLine / sizeof(T) != 0 ? std::bit_floor(kCacheLine / sizeof(T)) : 1;
    // At most N/8: a consumer stopped mid-drain then holds back at most an eighth of the ring, and
    // rings of fewer than 16 slots (the loops' view and command rings) free every slot at once.
    static constexpr std::size_t kFreeCap = N / 8 != 0 ? N / 8 : 1;
    static constexpr std::size_t kFreeBatch = kPerLine < kFreeCap ? kPerLine : kFreeCap;

    void take_and_free(std::uint64_t taken) noexcept {
        taken_.store(taken, std::memory_order_release);
        tail_.store(taken, std::memory_order_release);
    }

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

    // Shared: the producer stores head_, the consumer reads it when its cached view runs out.
    alignas(kCacheLine) std::atomic<std::uint64_t> head_{0};
    // The producer's own line: its index (it never reads head_ back) and its view of tail_.
    alignas(kCacheLine) std::uint64_t head_own_ = 0;
    std::uint64_t tail_cache_ = 0;
    // Shared: the consumer stores tail_ (slots below it are free), the producer reads it when
    // its cached view says full.
    alignas(kCacheLine) std::atomic<std::uint64_t> tail_{0};
    // The consumer's own line: its index (next item to take; atomic because size() reads it from
    // any thread, relaxed loads by the consumer itself) and its view of head_.
    alignas(kCacheLine) std::atomic<std::uint64_t> taken_{0};
    std::uint64_t head_cache_ = 0;
    alignas(kCacheLine) T slots_[N]{};
    // Keeps whatever follows this object off the last slot's cache line.
    alignas(kCacheLine) char tail_pad_[kCacheLine]{};
};

}  // namespace teleop::ipc
