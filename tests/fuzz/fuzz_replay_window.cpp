// The replay window against a reference model: a fuzzed sequence of sequence numbers (near the
// highest, far ahead, far behind, 0, 2^64 - 1, wrapping the bitmap) and resets, every verdict
// compared with the set of numbers actually seen (docs/protocol.md, "Replay window"): fresh iff
// above the highest, stale iff 0 or at least `size` below it, else replayed iff seen before.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>
#include <set>

#include "ipc/link/replay.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace teleop::link;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    FuzzedDataProvider in(data, size);
    const std::uint32_t window = in.ConsumeIntegralInRange<std::uint32_t>(0, ReplayWindow::kMaxSize + 8);
    ReplayWindow w(window);
    const std::uint32_t n = w.size();
    FUZZ_REQUIRE(n >= 1 && n <= ReplayWindow::kMaxSize);
    std::set<std::uint64_t> seen;
    std::uint64_t highest = 0;
    while (in.remaining_bytes() > 0) {
        std::uint64_t seq;
        switch (in.ConsumeIntegralInRange<int>(0, 7)) {
            case 0: w.reset(); seen.clear(); highest = 0; continue;
            case 1: seq = in.ConsumeIntegral<std::uint64_t>(); break;
            case 2: seq = highest + in.ConsumeIntegralInRange<std::uint64_t>(0, 3 * ReplayWindow::kMaxSize); break;
            default: seq = highest - in.ConsumeIntegralInRange<std::uint64_t>(0, n + 2); break;
        }
        ReplayVerdict want;
        if (seq > highest) want = ReplayVerdict::kFresh;
        else if (seq == 0 || highest - seq >= n) want = ReplayVerdict::kStale;
        else want = seen.count(seq) ? ReplayVerdict::kReplayed : ReplayVerdict::kReordered;
        FUZZ_REQUIRE(w.check(seq) == want);
        const bool record = in.ConsumeBool();  // the endpoint checks first, accepts after the tag
        if (!record) continue;
        FUZZ_REQUIRE(w.accept(seq) == want);
        if (want == ReplayVerdict::kFresh) highest = seq;
        if (want == ReplayVerdict::kFresh || want == ReplayVerdict::kReordered) seen.insert(seq);
        while (!seen.empty() && highest - *seen.begin() >= n) seen.erase(seen.begin());  // bounded model
        FUZZ_REQUIRE(w.highest() == highest);
    }
    return 0;
}
