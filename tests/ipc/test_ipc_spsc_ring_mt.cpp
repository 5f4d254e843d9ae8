// SpscRing two-thread stress: one producer, one consumer, every item checked for order and loss.
// The default and ASan builds move 10 million items through a 64-slot ring (the floor),
// plus 200,000 through a 2-slot ring. Under TSan every atomic access goes through the race
// detector (about 20x slower here), so the TSan build moves 2 million + 40,000: enough to wrap the
// 64-slot ring ~30,000 times with the detector watching. Measured on the 2-core dev box with pure
// spinning, idle: 10 M + 1 M items took 1.0 s default and 20.5 s under TSan (over the ~20 s
// budget before any load from other builds); 2 M + 0.2 M took 2.9 s under TSan. With the backoff
// below and the box at load 7.7: 3.1 s default, 9.2 s ASan, 3.9 s TSan.
#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>

#include "ipc/spsc_ring.hpp"
// cmocka.h defines fail() and friends as macros: include it after every standard header.
#include "tests/support/cmocka.hpp"

using teleop::ipc::SpscRing;

#if defined(__SANITIZE_THREAD__)
constexpr std::uint64_t kItems = 2'000'000;
#else
constexpr std::uint64_t kItems = 10'000'000;
#endif

struct Item {
    std::uint64_t seq;
    std::uint64_t check;  // derived from seq: a torn or stale slot shows up as a mismatch
};
constexpr std::uint64_t check_of(std::uint64_t seq) { return seq * 0x9E3779B97F4A7C15ull ^ 0xA5A5A5A5u; }

// Spin a little, then yield: the two threads are not pinned and other builds share the two
// cores, so both may land on one CPU, where pure spinning would let only N items through per
// scheduler time slice.
struct Backoff {
    int spins = 0;
    void operator()() {
        if (++spins > 64) {
            spins = 0;
            std::this_thread::yield();
        }
    }
};

template <std::size_t N>
static void stress(std::uint64_t items) {
    auto ring = std::make_unique<SpscRing<Item, N>>();
    std::atomic<bool> go{false};
    std::thread producer([&] {
        while (!go.load(std::memory_order_acquire)) std::this_thread::yield();
        Backoff wait;
        for (std::uint64_t i = 0; i < items; ++i) {
            const Item it{i, check_of(i)};
            while (!ring->try_push(it)) wait();
        }
    });
    std::uint64_t expected = 0, bad_order = 0, bad_check = 0, max_size = 0;
    go.store(true, std::memory_order_release);
    Backoff wait;
    while (expected < items) {
        Item it{};
        if (!ring->try_pop(it)) {
            wait();
            continue;
        }
        if (it.seq != expected) ++bad_order;
        if (it.check != check_of(it.seq)) ++bad_check;
        ++expected;
        const std::uint64_t sz = ring->size();
        if (sz > max_size) max_size = sz;
    }
    producer.join();
    assert_int_equal(bad_order, 0);
    assert_int_equal(bad_check, 0);
    assert_int_equal(expected, items);
    assert_true(max_size <= N);
    assert_true(ring->empty());
    Item extra{};
    assert_false(ring->try_pop(extra));  // nothing left over, nothing duplicated
}

// The batch calls on both sides: the producer pushes runs of 1..13 items (try_push_n stores what
// fits), the consumer rotates try_pop_n (up to 7), consume_all, front/pop and try_pop, so every mix
// of batch and single calls meets at every offset of the wrap, and single pops that leave taken
// slots unfreed (free_batch() is 4 for these 16-byte items in 64 slots) meet batch pops that free
// them.
template <std::size_t N>
static void stress_batches(std::uint64_t items) {
    auto ring = std::make_unique<SpscRing<Item, N>>();
    std::atomic<bool> go{false};
    std::thread producer([&] {
        while (!go.load(std::memory_order_acquire)) std::this_thread::yield();
        Backoff wait;
        Item buf[13];
        for (std::uint64_t i = 0, run = 1; i < items; run = run % 13 + 1) {
            const std::uint64_t n = run < items - i ? run : items - i;
            for (std::uint64_t k = 0; k < n; ++k) buf[k] = Item{i + k, check_of(i + k)};
            std::uint64_t done = 0;
            while (done < n) {
                const std::size_t got = ring->try_push_n(buf + done, static_cast<std::size_t>(n - done));
                if (got == 0) wait();
                done += got;
            }
            i += n;
        }
    });
    std::uint64_t expected = 0, bad_order = 0, bad_check = 0, round = 0;
    const auto take = [&](const Item& it) {
        if (it.seq != expected) ++bad_order;
        if (it.check != check_of(it.seq)) ++bad_check;
        ++expected;
    };
    go.store(true, std::memory_order_release);
    Backoff wait;
    while (expected < items) {
        std::size_t got = 0;
        switch (round++ % 4) {
            case 0: {
                Item out[7];
                got = ring->try_pop_n(out, 7);
                for (std::size_t k = 0; k < got; ++k) take(out[k]);
                break;
            }
            case 1: got = ring->consume_all(take); break;
            case 2:
                if (const Item* f = ring->front()) {
                    take(*f);
                    ring->pop();
                    got = 1;
                }
                break;
            default: {
                Item it{};
                if (ring->try_pop(it)) {
                    take(it);
                    got = 1;
                }
            }
        }
        if (got == 0) wait();
    }
    producer.join();
    assert_int_equal(bad_order, 0);
    assert_int_equal(bad_check, 0);
    assert_int_equal(expected, items);
    assert_true(ring->empty());
}

// The publishing rule, by handshake: once try_push has returned, a consumer that looks finds the
// item (nothing is held back until more items fill a line). The producer pushes a burst of 1..9
// items and then says "pushed up to k" on a flag of its own; the consumer, having seen the flag,
// must get every item of the burst from as many try_pops, with no empty answer in between, then
// acknowledges; only then does the producer push the next burst. A producer that published only
// while the consumer looked idle fails this (checked against such a variant): the consumer takes
// the first item while the producer stores the second, which then waits for a later push.
static void pushed_items_visible_when_push_returns(void**) {
    constexpr std::uint64_t kRounds = kItems / 100;
    auto ring = std::make_unique<SpscRing<std::uint64_t, 64>>();
    alignas(64) std::atomic<std::uint64_t> pushed{0};
    alignas(64) std::atomic<std::uint64_t> acked{0};
    std::atomic<bool> stop{false};
    std::thread producer([&] {
        std::uint64_t next = 1;
        for (std::uint64_t r = 0; r < kRounds; ++r) {
            const std::uint64_t burst = 1 + r % 9;  // the ring is empty here: a burst always fits
            for (std::uint64_t i = 0; i < burst; ++i) {
                while (!ring->try_push(next)) std::this_thread::yield();
                ++next;
            }
            pushed.store(next - 1, std::memory_order_release);
            while (acked.load(std::memory_order_acquire) != next - 1) std::this_thread::yield();
            if (stop.load(std::memory_order_acquire)) return;
        }
    });
    std::uint64_t missed = 0, wrong = 0, expect = 1;
    for (std::uint64_t r = 0; r < kRounds && missed == 0; ++r) {
        const std::uint64_t last = expect + r % 9;
        while (pushed.load(std::memory_order_acquire) != last) std::this_thread::yield();
        for (; expect <= last; ++expect) {
            std::uint64_t v = 0;
            if (!ring->try_pop(v)) {  // the item was pushed (the flag says so) but is not visible
                ++missed;
                stop.store(true, std::memory_order_release);
                break;
            }
            if (v != expect) ++wrong;
        }
        acked.store(last, std::memory_order_release);
    }
    producer.join();
    assert_int_equal(missed, 0);
    assert_int_equal(wrong, 0);
    assert_true(ring->empty());
}

// The freeing rule, by handshake: a consumer that drains the ring (try_pop until it says empty)
// has freed every slot, so the producer, told so, pushes exactly N; a consumer that takes a run of
// free_batch() items has freed that run, so the producer pushes exactly free_batch() more.
static void freed_slots_reach_the_producer(void**) {
    constexpr std::size_t kN = 64;
    using Ring = SpscRing<std::uint64_t, kN>;
    constexpr std::uint64_t kRounds = kItems / 2000;
    auto ring = std::make_unique<Ring>();
    alignas(64) std::atomic<std::uint64_t> filled{0};
    alignas(64) std::atomic<std::uint64_t> drained{0};
    std::uint64_t short_fills = 0;
    std::thread producer([&] {
        std::uint64_t next = 0;
        for (std::uint64_t r = 1; r <= kRounds; ++r) {
            std::size_t n = 0;
            while (ring->try_push(next)) ++next, ++n;
            // Round 1 starts empty, odd rounds follow a drain, even ones a run of free_batch().
            if (n != (r % 2 == 1 ? kN : Ring::free_batch())) ++short_fills;
            filled.store(r, std::memory_order_release);
            while (drained.load(std::memory_order_acquire) != r) std::this_thread::yield();
        }
    });
    std::uint64_t expect = 0, bad = 0;
    for (std::uint64_t r = 1; r <= kRounds; ++r) {
        while (filled.load(std::memory_order_acquire) != r) std::this_thread::yield();
        std::uint64_t v = 0;
        if (r % 2 == 1) {
            for (std::size_t i = 0; i < Ring::free_batch(); ++i) {  // the ring is full: a run
                if (!ring->try_pop(v) || v != expect) ++bad;
                ++expect;
            }
        } else {
            while (ring->try_pop(v)) bad += v != expect++;
        }
        drained.store(r, std::memory_order_release);
    }
    producer.join();
    assert_int_equal(short_fills, 0);
    assert_int_equal(bad, 0);
}

static void small_ring_order_and_no_loss(void**) { stress<64>(kItems); }
static void batches_order_and_no_loss(void**) { stress_batches<64>(kItems / 5); }
static void batches_on_a_tiny_ring(void**) { stress_batches<4>(kItems / 50); }
// A ring of 2 keeps both sides on the full/empty edge: every push and pop re-reads the peer index.
static void tiny_ring_edge_of_full(void**) { stress<2>(kItems / 50); }

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(small_ring_order_and_no_loss),
        cmocka_unit_test(tiny_ring_edge_of_full),
        cmocka_unit_test(batches_order_and_no_loss),
        cmocka_unit_test(batches_on_a_tiny_ring),
        cmocka_unit_test(pushed_items_visible_when_push_returns),
        cmocka_unit_test(freed_slots_reach_the_producer),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
