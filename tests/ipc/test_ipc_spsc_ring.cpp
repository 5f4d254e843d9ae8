// SpscRing single-thread semantics: empty, full, wrap-around, front/pop, a large odd-sized item.
#include <cstring>
#include <memory>

#include "ipc/spsc_ring.hpp"
// cmocka.h defines fail() and friends as macros: include it after every standard header.
#include "tests/support/cmocka.hpp"

using teleop::ipc::SpscRing;

static void starts_empty(void**) {
    SpscRing<int, 4> ring;
    int out = -7;
    assert_true(ring.empty());
    assert_false(ring.full());
    assert_int_equal(ring.size(), 0);
    assert_false(ring.try_pop(out));
    assert_int_equal(out, -7);  // untouched on failure
    assert_null(ring.front());
    assert_int_equal((SpscRing<int, 4>::capacity()), 4);
}

static void fills_to_capacity_then_refuses(void**) {
    SpscRing<int, 4> ring;
    for (int i = 0; i < 4; ++i) assert_true(ring.try_push(i));
    assert_true(ring.full());
    assert_int_equal(ring.size(), 4);
    assert_false(ring.try_push(99));  // full: refused, nothing overwritten
    int out = 0;
    for (int i = 0; i < 4; ++i) {
        assert_true(ring.try_pop(out));
        assert_int_equal(out, i);
    }
    assert_true(ring.empty());
    assert_false(ring.try_pop(out));
}

static void wraps_around_many_times(void**) {
    SpscRing<std::uint32_t, 8> ring;
    std::uint32_t next_in = 0, next_out = 0;
    // Uneven batch sizes walk head and tail across the slot boundary at every offset.
    for (int round = 0; round < 1000; ++round) {
        const int batch = 1 + round % 8;
        for (int i = 0; i < batch; ++i) assert_true(ring.try_push(next_in++));
        assert_int_equal(ring.size(), batch);
        for (int i = 0; i < batch; ++i) {
            std::uint32_t v = 0;
            assert_true(ring.try_pop(v));
            assert_int_equal(v, next_out++);
        }
        assert_true(ring.empty());
    }
    // Interleaved: keep the ring partly full while wrapping.
    for (int i = 0; i < 5; ++i) assert_true(ring.try_push(next_in++));
    for (int i = 0; i < 10000; ++i) {
        assert_true(ring.try_push(next_in++));
        std::uint32_t v = 0;
        assert_true(ring.try_pop(v));
        assert_int_equal(v, next_out++);
        assert_int_equal(ring.size(), 5);
    }
}

template <class Ring>
static int front_value(Ring& ring) {
    const int* f = ring.front();
    return f == nullptr ? -1 : *f;
}

static void front_and_pop(void**) {
    SpscRing<int, 2> ring;
    assert_true(ring.try_push(10));
    assert_true(ring.try_push(11));
    assert_non_null(ring.front());
    assert_int_equal(front_value(ring), 10);
    assert_int_equal(front_value(ring), 10);  // front does not consume
    ring.pop();
    assert_int_equal(front_value(ring), 11);
    assert_true(ring.try_push(12));  // the freed slot is reusable at once
    assert_true(ring.full());
    ring.pop();
    assert_int_equal(front_value(ring), 12);
    ring.pop();
    assert_null(ring.front());
}

static void batch_calls(void**) {
    SpscRing<int, 8> ring;
    int in[12], out[12];
    for (int i = 0; i < 12; ++i) in[i] = 100 + i;
    assert_int_equal(ring.try_push_n(in, 5), 5);
    assert_int_equal(ring.try_pop_n(out, 3), 3);  // fewer than available: the rest stays
    for (int i = 0; i < 3; ++i) assert_int_equal(out[i], 100 + i);
    // 2 left at slots 3, 4: 6 more fit (wrapping past slot 7), the 7th is refused.
    assert_int_equal(ring.try_push_n(in + 5, 7), 6);
    assert_true(ring.full());
    assert_int_equal(ring.try_push_n(in, 1), 0);
    int seen = 0, next = 103;
    assert_int_equal(ring.consume_all([&](const int& v) {
        assert_int_equal(v, next++);
        ++seen;
    }),
                     8);
    assert_int_equal(seen, 8);
    assert_true(ring.empty());
    assert_int_equal(ring.try_pop_n(out, 4), 0);
    assert_int_equal(ring.consume_all([](const int&) { fail(); }), 0);
    // Single and batch calls interleave at every offset of the wrap.
    int pushed = 0, popped = 0;
    for (int round = 0; round < 200; ++round) {
        const int n = 1 + round % 8;
        for (int i = 0; i < n; ++i) in[i] = pushed + i;
        assert_int_equal(ring.try_push_n(in, static_cast<std::size_t>(n)), n);
        pushed += n;
        if (round % 2 == 0) {
            int v = 0;
            assert_true(ring.try_pop(v));
            assert_int_equal(v, popped++);
        }
        const std::size_t got = ring.try_pop_n(out, 8);
        for (std::size_t i = 0; i < got; ++i) assert_int_equal(out[i], popped++);
        assert_true(ring.empty());
    }
}

// 3 + 8 + 4*8 + 5 bytes: not a multiple of 8, larger than a register, with padding inside.
struct Odd {
    char tag[3];
    std::uint64_t seq;
    double v[4];
    char tail[5];
};

static void carries_odd_sized_items_intact(void**) {
    static_assert(sizeof(Odd) % 8 == 0 && sizeof(Odd) > 40);
    auto ring = std::make_unique<SpscRing<Odd, 16>>();
    for (std::uint64_t round = 0; round < 50; ++round) {
        for (std::uint64_t i = 0; i < 11; ++i) {
            Odd o{};
            const std::uint64_t n = round * 11 + i;
            std::memcpy(o.tag, "abc", 3);
            o.seq = n;
            for (int k = 0; k < 4; ++k) o.v[k] = static_cast<double>(n) * 0.25 + k;
            std::memcpy(o.tail, "wxyz", 5);
            assert_true(ring->try_push(o));
        }
        for (std::uint64_t i = 0; i < 11; ++i) {
            Odd o{};
            const std::uint64_t n = round * 11 + i;
            assert_true(ring->try_pop(o));
            assert_memory_equal(o.tag, "abc", 3);
            assert_int_equal(o.seq, n);
            for (int k = 0; k < 4; ++k) assert_true(o.v[k] == static_cast<double>(n) * 0.25 + k);
            assert_string_equal(o.tail, "wxyz");
        }
    }
}

// The consumer frees slots a run of free_batch() at a time (a line of items, at most N/8), and at
// once when it takes the last item its view of head_ holds; batch pops free everything taken.
static void frees_slots_a_run_at_a_time(void**) {
    static_assert(SpscRing<std::uint64_t, 64>::free_batch() == 8);     // a line of 8-byte items
    static_assert(SpscRing<std::uint32_t, 1024>::free_batch() == 16);  // a line of 4-byte items
    static_assert(SpscRing<std::uint64_t, 8>::free_batch() == 1);      // N/8 caps small rings
    static_assert(SpscRing<Odd, 1024>::free_batch() == 1);             // items over half a line
    auto ring = std::make_unique<SpscRing<std::uint64_t, 64>>();
    std::uint64_t in = 0, out = 0, v = 0;
    for (int i = 0; i < 64; ++i) assert_true(ring->try_push(in++));
    for (int i = 0; i < 3; ++i) {
        assert_true(ring->try_pop(v));
        assert_int_equal(v, out++);
    }
    assert_int_equal(ring->size(), 61);   // size counts what is not taken yet
    assert_false(ring->try_push(in));     // the 3 taken slots are not freed yet
    for (int i = 0; i < 5; ++i) assert_true(ring->try_pop(v));
    out += 5;
    for (int i = 0; i < 8; ++i) assert_true(ring->try_push(in++));  // a run of 8 freed
    assert_false(ring->try_push(in));
    // A batch pop frees everything taken so far, the single pops before it included.
    for (int i = 0; i < 3; ++i) assert_true(ring->try_pop(v));
    out += 3;
    std::uint64_t batch[2];
    assert_int_equal(ring->try_pop_n(batch, 1), 1);
    assert_int_equal(batch[0], out++);
    for (int i = 0; i < 4; ++i) assert_true(ring->try_push(in++));
    assert_false(ring->try_push(in));
    // Draining until empty frees every slot: the whole ring is usable again.
    while (ring->try_pop(v)) assert_int_equal(v, out++);
    assert_int_equal(out, in);
    assert_true(ring->empty());
    for (int i = 0; i < 64; ++i) assert_true(ring->try_push(in++));
    assert_false(ring->try_push(in));
    // The last item of the consumer's view frees at once, mid-run: 3 taken of 3 seen.
    while (ring->try_pop(v)) assert_int_equal(v, out++);
    for (int i = 0; i < 3; ++i) assert_true(ring->try_push(in++));
    for (int i = 0; i < 3; ++i) assert_true(ring->try_pop(v));
    out += 3;
    for (int i = 0; i < 64; ++i) assert_true(ring->try_push(in++));
    assert_false(ring->try_push(in));
    assert_int_equal(v, out - 1);
}

// The layout promise of the header, checked by the compiler: the two shared indices and the two
// threads' own lines, then the slots and a trailing pad.
static_assert(alignof(SpscRing<char, 2>) >= teleop::ipc::kCacheLine);
static_assert(sizeof(SpscRing<char, 2>) >= 6 * teleop::ipc::kCacheLine);

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(starts_empty),
        cmocka_unit_test(fills_to_capacity_then_refuses),
        cmocka_unit_test(wraps_around_many_times),
        cmocka_unit_test(front_and_pop),
        cmocka_unit_test(batch_calls),
        cmocka_unit_test(carries_odd_sized_items_intact),
        cmocka_unit_test(frees_slots_a_run_at_a_time),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
