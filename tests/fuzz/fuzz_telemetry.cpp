// The telemetry reader on fuzzed segment files. Two kinds of input: raw bytes as the whole file,
// and (structure-aware) a real segment, made at start-up by the product's writer with two channels
// of every field type and samples written past a wrap, with fuzzed (offset, bytes) patches laid
// over it, so the header checks pass often enough to reach the descriptors, the rings and the
// per-slot sequence numbers. Each file goes to /dev/shm/teleop-fuzz<pid> and is read the way
// teleop-telemetry reads it: SegmentReader::open (a specific message or a reader), a cursor on
// every channel from the oldest and from the newest sample, up to 64 samples each, every field
// formatted. Nothing may crash; a sample handed out is never outside the mapping (ASan sees it).
#include <fcntl.h>
#include <unistd.h>

#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "ipc/telemetry_reader.hpp"
#include "ipc/telemetry_writer.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace teleop::ipc;

namespace {

std::string g_name, g_path;
std::vector<std::uint8_t> g_template;

struct Sample {
    std::uint8_t a;
    std::int8_t b;
    std::uint16_t c;
    std::int16_t d;
    std::uint32_t e;
    std::int32_t f;
    float g;
    std::uint64_t h;
    std::int64_t i;
    double j;
};

bool make_template() {
    Schema s;
    ChannelSpec& fast = s.channel("fast", 1000.0, 8);
    TELEOP_TELEMETRY_FIELD(fast, Sample, a, "");
    TELEOP_TELEMETRY_FIELD(fast, Sample, b, "");
    TELEOP_TELEMETRY_FIELD(fast, Sample, c, "");
    TELEOP_TELEMETRY_FIELD(fast, Sample, d, "");
    TELEOP_TELEMETRY_FIELD(fast, Sample, e, "");
    TELEOP_TELEMETRY_FIELD(fast, Sample, f, "");
    TELEOP_TELEMETRY_FIELD(fast, Sample, g, "N");
    TELEOP_TELEMETRY_FIELD(fast, Sample, h, "");
    TELEOP_TELEMETRY_FIELD(fast, Sample, i, "ns");
    TELEOP_TELEMETRY_FIELD(fast, Sample, j, "rad");
    fast.sample_size(sizeof(Sample));
    ChannelSpec& slow = s.channel("slow", 10.0, 4);
    TELEOP_TELEMETRY_FIELD(slow, Sample, j, "m");
    slow.sample_size(sizeof(Sample));
    auto seg = Segment::create(g_name, s);
    if (!seg) return false;
    auto w = seg.value()->writer("fast");
    auto w2 = seg.value()->writer("slow");
    if (!w || !w2) return false;
    for (int n = 0; n < 13; ++n) {
        Sample x{static_cast<std::uint8_t>(n), -1, 2, -3, 4, -5, 0.5f, 6, -7, 1.25 * n};
        w.value().write_as(x);
        if (n % 3 == 0) w2.value().write_as(x);
    }
    std::ifstream f(seg.value()->path(), std::ios::binary);
    g_template.assign(std::istreambuf_iterator<char>(f), {});
    return !g_template.empty();
}

void write_file(const std::vector<std::uint8_t>& bytes) {
    const int fd = open(g_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (fd < 0) std::abort();
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = write(fd, bytes.data() + done, bytes.size() - done);
        if (n <= 0) std::abort();
        done += static_cast<std::size_t>(n);
    }
    close(fd);
}

void read_all(const SegmentReader& r) {
    char text[64];
    for (std::size_t c = 0; c < r.info().channels.size(); ++c) {
        for (auto from : {ChannelCursor::Start::oldest, ChannelCursor::Start::latest}) {
            ChannelCursor cur = r.cursor(c, from);
            std::vector<std::byte> buf(cur.spec().effective_sample_bytes());
            for (int i = 0; i < 64 && cur.next(buf.data()) == ChannelCursor::Poll::sample; ++i)
                for (const FieldSpec& f : cur.spec().fields) {
                    (void)field_value(f, buf.data());
                    FUZZ_REQUIRE(format_field(f, buf.data(), text, sizeof text) < static_cast<int>(sizeof text));
                }
            (void)cur.lost();
            (void)cur.written();
        }
    }
    (void)writer_state_name(r.writer_state());
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    g_name = "fuzz" + std::to_string(getpid());
    g_path = "/dev/shm/teleop-" + g_name;
    const bool ok = make_template();  // the writer removes its file when it goes out of scope
    unlink(g_path.c_str());
    return ok ? 0 : 1;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    FuzzedDataProvider in(data, size);
    std::vector<std::uint8_t> file;
    if (in.ConsumeBool()) {
        file = in.ConsumeRemainingBytes<std::uint8_t>();
    } else {
        file = g_template;
        if (in.ConsumeIntegralInRange<int>(0, 15) == 0) file.resize(in.ConsumeIntegralInRange<std::size_t>(0, file.size() + 64));
        while (in.remaining_bytes() > 0 && !file.empty()) {
            const std::size_t at = in.ConsumeIntegralInRange<std::size_t>(0, file.size() - 1);
            const std::vector<std::uint8_t> patch = in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(1, 8));
            for (std::size_t k = 0; k < patch.size() && at + k < file.size(); ++k) file[at + k] = patch[k];
        }
    }
    write_file(file);
    {
        SegmentInfo info;
        std::vector<std::uint64_t> rings;
        const std::string err = decode_segment(reinterpret_cast<const std::byte*>(file.data()), file.size(), info, rings);
        auto r = SegmentReader::open(g_name);
        FUZZ_REQUIRE(static_cast<bool>(r) == err.empty());
        if (r) read_all(r.value());
        else FUZZ_REQUIRE(!r.error().empty());
    }
    unlink(g_path.c_str());
    return 0;
}
