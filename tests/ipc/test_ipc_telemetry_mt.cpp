// Telemetry seqlock under a concurrent writer (runs under TSan): one writer thread hammers a small
// ring, two reader threads poll it. Every delivered sample must be internally consistent (no torn
// copy), numbered exactly as the cursor says (so lost-sample accounting is exact), and in order.
#include <atomic>
#include <cstdint>
#include <cstring>
#include <string>
#include <thread>

#include "ipc/telemetry_reader.hpp"
#include "ipc/telemetry_writer.hpp"
#include "tests/ipc/telemetry_test_util.hpp"
// cmocka.h defines fail() and friends as macros: include it after every standard header.
#include "tests/support/cmocka.hpp"

using namespace teleop::ipc;

#if defined(__SANITIZE_THREAD__)
constexpr std::uint64_t kSamples = 100'000;
#else
constexpr std::uint64_t kSamples = 300'000;
#endif

namespace {

// 44 bytes: five full words and a 4-byte tail word, all derived from the sample number.
struct Wide {
    std::uint64_t n;
    std::uint64_t w[4];
    std::uint32_t tail;
};
static_assert(sizeof(Wide) == 48);  // padded; the channel declares 44 bytes

constexpr std::uint64_t mix(std::uint64_t n, std::uint64_t k) { return (n + 1) * 0x9E3779B97F4A7C15ull ^ (k << 56); }

struct ReaderResult {
    std::uint64_t delivered = 0, lost = 0, torn = 0, misnumbered = 0;
};

void read_until_done(const SegmentReader& r, std::atomic<int>& ready, const std::atomic<bool>& done,
                     std::atomic<std::uint64_t>& seen, ReaderResult& res) {
    auto cur = r.cursor(0, ChannelCursor::Start::oldest);
    ready.fetch_add(1);
    Wide s{};
    std::uint64_t last = 0, idle = 0;
    bool any = false;
    for (;;) {
        const bool finished = done.load(std::memory_order_acquire);
        while (cur.next(&s) == ChannelCursor::Poll::sample) {
            bool ok = s.tail == static_cast<std::uint32_t>(mix(s.n, 9));
            for (std::uint64_t k = 0; k < 4; ++k) ok = ok && s.w[k] == mix(s.n, k);
            if (!ok) ++res.torn;
            if (s.n != cur.position() - 1 || (any && s.n <= last)) ++res.misnumbered;
            last = s.n;
            any = true;
        }
        seen.store(cur.position(), std::memory_order_release);
        if (finished) break;  // drained after the writer's last sample
        // Now and then, give a writer that shares this CPU its turn (other builds load the box).
        if (++idle % 1024 == 0) std::this_thread::yield();
    }
    res.delivered = cur.delivered();
    res.lost = cur.lost();
}

}  // namespace

static void seqlock_under_concurrent_writer(void**) {
    const std::string name = test::unique_name("mt");
    Schema schema;
    auto& ch = schema.channel("wide", 1000.0, 16);
    TELEOP_TELEMETRY_FIELD(ch, Wide, n, "");
    ch.field_at("w0", FieldType::u64, "", 8).field_at("tail", FieldType::u32, "", 40).sample_size(44);
    auto seg = Segment::create(name, schema);
    assert_true(static_cast<bool>(seg));
    auto writer = std::move(seg.value()->writer("wide")).value();
    auto reader = SegmentReader::open(name);
    assert_true(static_cast<bool>(reader));

    std::atomic<bool> done{false};
    std::atomic<int> ready{0};
    ReaderResult a, b;
    std::atomic<std::uint64_t> seen_a{0}, seen_b{0};
    std::thread ta([&] { read_until_done(reader.value(), ready, done, seen_a, a); });
    std::thread tb([&] { read_until_done(reader.value(), ready, done, seen_b, b); });
    while (ready.load() != 2) {
    }
    std::atomic<std::uint64_t> writer_pace{0};
    for (std::uint64_t n = 0; n < kSamples; ++n) {
        Wide s{n, {mix(n, 0), mix(n, 1), mix(n, 2), mix(n, 3)}, static_cast<std::uint32_t>(mix(n, 9))};
        writer.write(&s);
        // Pace the writer a little (a real one writes at 1 kHz), so the readers keep up often
        // enough to read slots that are being rewritten under them.
        for (int spin = 0; spin < 64; ++spin) writer_pace.fetch_add(1, std::memory_order_relaxed);
        // Every 64 samples wait until both readers have caught up to the previous 64: whatever the
        // scheduler does on two loaded cores, they read while this thread overwrites the ring.
        if (n % 64 == 63) {
            while (seen_a.load(std::memory_order_acquire) + 64 < n || seen_b.load(std::memory_order_acquire) + 64 < n) {
                std::this_thread::yield();
            }
        }
    }
    done.store(true, std::memory_order_release);
    ta.join();
    tb.join();
    for (const ReaderResult* r : {&a, &b}) {
        assert_int_equal(r->torn, 0);
        assert_int_equal(r->misnumbered, 0);
        assert_int_equal(r->delivered + r->lost, kSamples);  // every sample is either read or counted lost
        assert_true(r->delivered >= 16);                      // at least the final ring's worth
    }
    print_message("readers: delivered %llu/%llu, lost %llu/%llu of %llu\n",
                  static_cast<unsigned long long>(a.delivered), static_cast<unsigned long long>(b.delivered),
                  static_cast<unsigned long long>(a.lost), static_cast<unsigned long long>(b.lost),
                  static_cast<unsigned long long>(kSamples));
}

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(seqlock_under_concurrent_writer)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
