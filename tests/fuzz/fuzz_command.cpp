// The command channel's records: a real CommandRing (the box's side) and a CommandWriter (a
// client's), and the fuzzer as a hostile or broken second party mapping the same segment
// read-write: it scribbles bytes anywhere (header, head, tail, records), forges records with a
// correct check word but any kind, value (NaN, huge) and unterminated object name, moves the head
// backwards or far ahead, while the legitimate writer submits and the box's drain runs (acks into
// a real telemetry channel). Properties: the handler only ever sees records whose check word and
// number are right, with the object name terminated; every record taken is acknowledged exactly
// once (accepted + refused = records taken); and the ring goes on: a record the legitimate writer
// publishes afterwards is handled, or refused as malformed, within a few ticks, never lost.
#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "ipc/command_drain.hpp"
#include "ipc/command_ring.hpp"
#include "ipc/telemetry_writer.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace teleop;
using namespace teleop::ipc;
using namespace teleop::ipc::command;

namespace {

struct Recorder final : CommandHandler {
    Reason handle(const CommandRecord& r, CommandState&) noexcept override {
        ++calls;
        if (r.kind == 0 && r.seq == 0) return Reason::malformed;  // the drain's malformed call
        FUZZ_REQUIRE(r.check == record_check(r));
        FUZZ_REQUIRE(std::memchr(r.object, '\0', kObjectNameBytes) != nullptr);
        last = r;
        ++records;
        return r.kind == static_cast<std::uint32_t>(Kind::status) ? Reason::accepted : Reason::unknown_kind;
    }
    std::uint64_t calls = 0, records = 0;
    CommandRecord last{};
};

std::string g_name;
std::unique_ptr<Segment> g_tm;
ChannelWriter* g_acks = nullptr;
ChannelWriter g_ack_writer;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    g_name = "fuzzcmd" + std::to_string(getpid());
    Schema s;
    add_command_channel(s);
    auto seg = Segment::create(g_name, s);
    if (!seg) return 1;
    g_tm = std::move(seg.value());
    auto w = g_tm->writer("command");
    if (!w) return 1;
    g_ack_writer = std::move(w.value());
    g_acks = &g_ack_writer;
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    FuzzedDataProvider in(data, size);
    auto ring = CommandRing::create(g_name);
    if (!ring) std::abort();
    auto writer = CommandWriter::open(g_name);
    if (!writer) std::abort();
    const int fd = open(command_segment_path(g_name).c_str(), O_RDWR);
    if (fd < 0) std::abort();
    void* m = mmap(nullptr, kSegmentBytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    close(fd);
    if (m == MAP_FAILED) std::abort();
    auto* seg = static_cast<std::uint8_t*>(m);
    Recorder handler;
    CommandDrain drain(*ring.value(), handler, g_acks);
    rt::Nanos now = 0;
    auto taken = [&]() { return drain.counters().accepted + drain.counters().refused; };

    while (in.remaining_bytes() > 0) {
        switch (in.ConsumeIntegralInRange<int>(0, 5)) {
            case 0: {  // the legitimate client
                const std::string obj = in.ConsumeRandomLengthString(40);
                (void)writer.value().submit(static_cast<Kind>(in.ConsumeIntegralInRange<std::uint32_t>(0, 9)),
                                            in.ConsumeFloatingPoint<double>(), obj);
                break;
            }
            case 1: {  // scribble anywhere
                const std::size_t at = in.ConsumeIntegralInRange<std::size_t>(0, kSegmentBytes - 1);
                const std::vector<std::uint8_t> b = in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(1, 16));
                for (std::size_t k = 0; k < b.size() && at + k < kSegmentBytes; ++k) seg[at + k] = b[k];
                break;
            }
            case 2: {  // a forged record with a correct check word, published by moving head
                std::uint64_t head;
                std::memcpy(&head, seg + kHeadOffset, sizeof head);
                CommandRecord r{};
                r.seq = in.ConsumeBool() ? head + 1 : in.ConsumeIntegral<std::uint64_t>();
                r.kind = in.ConsumeIntegralInRange<std::uint32_t>(0, 12);
                r.value = in.ConsumeFloatingPoint<double>();
                const std::vector<std::uint8_t> name = in.ConsumeBytes<std::uint8_t>(kObjectNameBytes);
                if (!name.empty()) std::memcpy(r.object, name.data(), name.size());
                r.check = record_check(r);
                std::memcpy(seg + kRecordsOffset + (head % kCapacity) * sizeof r, &r, sizeof r);
                const std::uint64_t h2 = head + 1;
                std::memcpy(seg + kHeadOffset, &h2, sizeof h2);
                break;
            }
            case 3: {  // head anywhere
                const std::uint64_t h = in.ConsumeIntegral<std::uint64_t>();
                std::memcpy(seg + kHeadOffset, &h, sizeof h);
                break;
            }
            default: {
                const std::uint64_t before = taken();
                drain.drain(now += rt::kMillisecond);
                FUZZ_REQUIRE(taken() - before <= kDrainPerTick);
                FUZZ_REQUIRE(handler.calls == taken());
                break;
            }
        }
    }
    // The ring goes on: drain what is there, then one legitimate record must come through.
    for (int i = 0; i < 8; ++i) drain.drain(now += rt::kMillisecond);
    const std::uint64_t records = handler.records, malformed = drain.counters().malformed;
    auto seq = writer.value().submit(Kind::status, 1.5, "tennis-ball");
    if (seq) {
        for (int i = 0; i < 6; ++i) drain.drain(now += rt::kMillisecond);
        const bool handled = handler.records > records && handler.last.seq == seq.value() &&
                             handler.last.kind == static_cast<std::uint32_t>(Kind::status);
        FUZZ_REQUIRE(handled || drain.counters().malformed > malformed);
    }
    munmap(m, kSegmentBytes);
    return 0;
}
