// Telemetry reader against bad segments made by hand (other version, truncated, foreign, corrupt)
// and against crashed or stopped readers: clear errors, never a crash, writer unaffected; a FIFO or
// a directory under a segment's name (no hang, its real name); a segment truncated under its writer.
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "ipc/telemetry_layout.hpp"
#include "ipc/telemetry_reader.hpp"
#include "ipc/telemetry_writer.hpp"
#include "tests/ipc/telemetry_test_util.hpp"
// cmocka.h defines fail() and friends as macros: include it after every standard header.
#include "tests/support/cmocka.hpp"

using namespace teleop::ipc;
using namespace teleop::ipc::test;
namespace L = teleop::ipc::layout;

namespace {

Schema small_schema() {
    Schema s;
    s.channel("state", 1000.0, 16).field("q", FieldType::f64, "rad").field("n", FieldType::u32, "");
    s.channel("force", 1000.0, 4).field("f", FieldType::f32, "N");
    return s;
}

// A good segment's bytes, to be damaged by each case.
std::vector<std::byte> good_image() {
    const std::string name = unique_name("img");
    auto seg = Segment::create(name, small_schema());
    assert_true(static_cast<bool>(seg));
    return read_segment_bytes(name);  // the segment is removed when seg goes out of scope
}

// Opens a hand-made segment and returns the reader's error ("" if it opened).
std::string open_error(const std::vector<std::byte>& bytes, std::size_t size) {
    const std::string name = unique_name("raw");
    assert_true(write_raw_segment(name, bytes.data(), size));
    auto r = SegmentReader::open(name);
    remove_segment(name);
    return r ? std::string() : r.error();
}

template <class T>
void poke(std::vector<std::byte>& b, std::size_t offset, T v) {
    std::memcpy(b.data() + offset, &v, sizeof v);
}

void expect_error(const std::string& err, const char* want) {
    if (strstr(err.c_str(), want) == nullptr) {
        print_error("error was: '%s'\nexpected it to contain: '%s'\n", err.c_str(), want);
        fail();
    }
}

constexpr std::size_t kChan0 = sizeof(L::SegmentHeader);
constexpr std::size_t kField0 = kChan0 + 2 * sizeof(L::ChannelDesc);

}  // namespace

static void good_image_opens(void**) {
    const auto img = good_image();
    assert_true(img.size() > 1000);
    assert_string_equal(open_error(img, img.size()).c_str(), "");
}

static void missing_segment(void**) {
    auto r = SegmentReader::open(unique_name("absent"));
    assert_false(static_cast<bool>(r));
    expect_error(r.error(), "does not exist: is its writer running?");
    expect_error(r.error(), "/dev/shm/teleop-");
}

static void other_version(void**) {
    auto img = good_image();
    poke<std::uint32_t>(img, offsetof(L::SegmentHeader, version), 2);
    expect_error(open_error(img, img.size()), "layout version 2, this reader understands version 1");
}

static void truncated(void**) {
    const auto img = good_image();
    expect_error(open_error(img, 50), "truncated: the file is 50 bytes, smaller than the 128-byte header");
    expect_error(open_error(img, img.size() - 64), "truncated: the header says");
    expect_error(open_error(img, 0), "truncated: the file is 0 bytes");
    auto longer = img;
    longer.resize(img.size() + 4096);
    expect_error(open_error(longer, longer.size()), "inconsistent size");
}

static void wrong_magic(void**) {
    auto img = good_image();
    poke<std::uint64_t>(img, 0, 0x1122334455667788ull);
    expect_error(open_error(img, img.size()), "not a teleop telemetry segment (magic 0x1122334455667788");
    poke<std::uint64_t>(img, 0, 0);
    expect_error(open_error(img, img.size()), "not initialised");
    poke<std::uint64_t>(img, 0, __builtin_bswap64(L::kMagic));
    expect_error(open_error(img, img.size()), "other byte order");
    std::vector<std::byte> text(4096, std::byte{'x'});
    expect_error(open_error(text, text.size()), "not a teleop telemetry segment");
}

static void inconsistent_layout(void**) {
    const auto good = good_image();
    auto img = good;
    poke<std::uint32_t>(img, kChan0 + offsetof(L::ChannelDesc, capacity), 1000);
    expect_error(open_error(img, img.size()), "channel 'state': capacity 1000 is not a power of two");
    img = good;
    poke<std::uint32_t>(img, kField0 + offsetof(L::FieldDesc, offset), 9);
    expect_error(open_error(img, img.size()), "channel 'state' field 'q': offset 9 + 8 bytes lies outside the 16-byte sample");
    img = good;
    poke<std::uint64_t>(img, kChan0 + sizeof(L::ChannelDesc) + offsetof(L::ChannelDesc, ring_offset), 1ull << 40);
    expect_error(open_error(img, img.size()), "channel 'force': ring [");
    img = good;
    poke<std::uint64_t>(img, kChan0 + sizeof(L::ChannelDesc) + offsetof(L::ChannelDesc, ring_offset), 0);
    expect_error(open_error(img, img.size()), "overlaps another part");
    img = good;
    std::memset(img.data() + kChan0, 'A', 32);  // name without NUL
    expect_error(open_error(img, img.size()), "channel 0: invalid or unterminated name");
    img = good;
    poke<std::uint8_t>(img, kField0 + sizeof(L::FieldDesc) + offsetof(L::FieldDesc, type), 99);
    expect_error(open_error(img, img.size()), "field 'n': unknown type code 99");
    img = good;
    poke<std::uint32_t>(img, offsetof(L::SegmentHeader, channel_count), 100000);
    expect_error(open_error(img, img.size()), "channel count 100000 outside [1, 64]");
    img = good;
    poke<std::uint32_t>(img, kChan0 + offsetof(L::ChannelDesc, field_count), 3);
    expect_error(open_error(img, img.size()), "do not follow the previous channel's");
    img = good;
    poke<std::uint32_t>(img, kChan0 + offsetof(L::ChannelDesc, slot_stride), 8);
    expect_error(open_error(img, img.size()), "sample size 16 / slot stride 8 inconsistent");
}

// Deterministic random damage to the header and descriptors: every result is "opens" or a
// message, and an image that opens can be polled safely.
static void random_header_damage_never_crashes(void**) {
    const auto good = good_image();
    const std::size_t hdr = kField0 + 3 * sizeof(L::FieldDesc);
    std::mt19937_64 rng(12345);
    const std::string name = unique_name("fuzz");
    int opened = 0, rejected = 0;
    for (int i = 0; i < 1500; ++i) {
        auto img = good;
        const int flips = 1 + static_cast<int>(rng() % 4);
        for (int k = 0; k < flips; ++k) img[8 + rng() % (hdr - 8)] ^= std::byte{static_cast<unsigned char>(1u << (rng() % 8))};
        assert_true(write_raw_segment(name, img.data(), img.size()));
        auto r = SegmentReader::open(name);
        if (!r) {
            assert_true(r.error().size() > 20);
            ++rejected;
            continue;
        }
        ++opened;
        std::vector<std::byte> buf(kMaxSampleBytes);
        for (std::size_t c = 0; c < r.value().info().channels.size(); ++c) {
            auto cur = r.value().cursor(c, ChannelCursor::Start::oldest);
            while (cur.next(buf.data()) == ChannelCursor::Poll::sample) {
            }
        }
    }
    remove_segment(name);
    assert_true(rejected > 0);
    assert_int_equal(opened + rejected, 1500);
}

// The reader's mapping is read-only: the kernel, not convention, keeps readers out.
static void reader_maps_read_only(void**) {
    const std::string name = unique_name("ro");
    auto seg = Segment::create(name, small_schema());
    auto r = SegmentReader::open(name);
    assert_true(static_cast<bool>(r));
    std::ifstream maps("/proc/self/maps");
    std::string line;
    int writer_maps = 0, reader_maps = 0;
    while (std::getline(maps, line)) {
        if (line.find(segment_path(name)) == std::string::npos) continue;
        const std::string perms = line.substr(line.find(' ') + 1, 4);
        if (perms == "rw-s") ++writer_maps;
        if (perms == "r--s") ++reader_maps;
    }
    assert_int_equal(writer_maps, 1);
    assert_int_equal(reader_maps, 1);
}

// Readers in other processes that crash mid-read or stop forever change nothing for the writer.
static void crashed_and_stopped_readers_do_not_affect_writer(void**) {
    const std::string name = unique_name("rdcrash");
    auto seg = Segment::create(name, small_schema());
    auto w = std::move(seg.value()->writer("state")).value();
    struct State {
        double q;
        std::uint32_t n;
        std::uint32_t pad;
    };
    for (std::uint32_t i = 0; i < 100; ++i) w.write_as(State{i * 0.5, i, 0});
    pid_t kids[2];
    for (int k = 0; k < 2; ++k) {
        kids[k] = fork();
        if (kids[k] == 0) {
            auto r = SegmentReader::open(name);
            if (!r) _exit(2);
            auto cur = r.value().cursor(0, ChannelCursor::Start::oldest);
            State s{};
            for (;;) {  // reads until it is stopped or killed, never exits on its own
                (void)cur.next(&s);
                if (k == 0 && cur.delivered() >= 16) raise(SIGKILL);  // crash while holding the map
            }
        }
    }
    int status = 0;
    waitpid(kids[0], &status, 0);
    assert_true(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    kill(kids[1], SIGSTOP);  // a reader that stops forever
    for (std::uint32_t i = 100; i < 20100; ++i) w.write_as(State{i * 0.5, i, 0});
    assert_int_equal(w.written(), 20100);
    auto r = SegmentReader::open(name);
    auto cur = r.value().cursor(0, ChannelCursor::Start::oldest);
    State s{};
    std::uint32_t expect = 20100 - 16;
    while (cur.next(&s) == ChannelCursor::Poll::sample) {
        assert_int_equal(s.n, expect);
        assert_true(s.q == expect * 0.5);
        ++expect;
    }
    assert_int_equal(expect, 20100);
    assert_int_equal(cur.lost(), 0);
    kill(kids[1], SIGKILL);
    waitpid(kids[1], &status, 0);
}

// A FIFO named like a segment: the reader says so at once (it used to block in open()), and a
// writer of that name replaces it instead of blocking; a directory is a directory, not "truncated".
static void fifo_or_directory_named_like_a_segment(void**) {
    alarm(20);  // a regression blocks in open(): end the suite with SIGALRM instead of hanging
    const std::string name = unique_name("fifo");
    remove_segment(name);
    assert_int_equal(mkfifo(segment_path(name).c_str(), 0640), 0);
    auto r = SegmentReader::open(name);
    assert_false(static_cast<bool>(r));
    expect_error(r.error(), "is a FIFO, not a telemetry segment");
    auto w = Segment::create(name, small_schema());
    assert_true(static_cast<bool>(w));
    assert_true(static_cast<bool>(SegmentReader::open(name)));
    w.value().reset();

    const std::string dir = unique_name("dir");
    assert_int_equal(mkdir(segment_path(dir).c_str(), 0750), 0);
    r = SegmentReader::open(dir);
    rmdir(segment_path(dir).c_str());
    assert_false(static_cast<bool>(r));
    expect_error(r.error(), "is a directory, not a telemetry segment");
    assert_null(strstr(r.error().c_str(), "truncated"));
    alarm(0);
}

// `truncate -s 0` of a live segment: the writer's next store would raise SIGBUS and kill the
// process. With the guard the store lands in private memory, the process lives, and the segment
// says it was truncated so its owner can stop safely.
static void truncated_under_the_writer_is_survived_and_reported(void**) {
    Segment::install_truncation_guard();
    const std::string name = unique_name("trunc");
    auto seg = Segment::create(name, small_schema());
    assert_true(static_cast<bool>(seg));
    auto w = std::move(seg.value()->writer("state")).value();
    const std::uint64_t sample[2] = {1, 2};
    w.write(sample);
    assert_false(seg.value()->truncated());
    assert_int_equal(truncate(segment_path(name).c_str(), 0), 0);
    for (int i = 0; i < 100; ++i) w.write(sample);  // every slot: each store after the fault too
    assert_true(seg.value()->truncated());
    assert_int_equal(w.written(), 101);
    seg.value().reset();  // removes the file as usual
    assert_false(segment_exists(name));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(good_image_opens),
        cmocka_unit_test(missing_segment),
        cmocka_unit_test(other_version),
        cmocka_unit_test(truncated),
        cmocka_unit_test(wrong_magic),
        cmocka_unit_test(inconsistent_layout),
        cmocka_unit_test(random_header_damage_never_crashes),
        cmocka_unit_test(reader_maps_read_only),
        cmocka_unit_test(crashed_and_stopped_readers_do_not_affect_writer),
        cmocka_unit_test(fifo_or_directory_named_like_a_segment),
        cmocka_unit_test(truncated_under_the_writer_is_survived_and_reported),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
