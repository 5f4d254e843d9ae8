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
// fits), the consumer alternates try_pop_n (up to 7), consume_all and single pops, so every mix of
// batch and single calls meets at every offset of the wrap.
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
        switch (round++ % 3) {
            case 0: {
                Item out[7];
                got = ring->try_pop_n(out, 7);
                for (std::size_t k = 0; k < got; ++k) take(out[k]);
                break;
            }
            case 1: got = ring->consume_all(take); break;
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
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
