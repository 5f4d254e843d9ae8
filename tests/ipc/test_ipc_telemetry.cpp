// Telemetry segment, single process: schema round trip, decoding by name without the writer's
// types, lost-sample counting, allocation-free writer, segment lifetime (clean exit, crash, reuse).
#include <sys/wait.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "ipc/telemetry_reader.hpp"
#include "ipc/telemetry_writer.hpp"
#include "tests/ipc/telemetry_test_util.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/alloc_interpose.hpp"
// cmocka.h defines fail() and friends as macros: include it after every standard header.
#include "tests/support/cmocka.hpp"

using namespace teleop::ipc;
using teleop::ipc::test::unique_name;

namespace {

struct HandSample {
    double torque_f1;     // N*m
    float angle_f2;       // rad
    std::int32_t status;
    std::uint64_t tick;
    std::uint8_t contact;
    std::int16_t raw;
};

Schema two_channel_schema() {
    Schema s;
    auto& hand = s.channel("hand", 1000.0, 64);
    TELEOP_TELEMETRY_FIELD(hand, HandSample, torque_f1, "N*m");
    TELEOP_TELEMETRY_FIELD(hand, HandSample, angle_f2, "rad");
    TELEOP_TELEMETRY_FIELD(hand, HandSample, status, "");
    TELEOP_TELEMETRY_FIELD(hand, HandSample, tick, "");
    TELEOP_TELEMETRY_FIELD(hand, HandSample, contact, "");
    TELEOP_TELEMETRY_FIELD(hand, HandSample, raw, "count");
    hand.sample_size(sizeof(HandSample));
    s.channel("link", 100.0, 8).field("rtt", FieldType::f64, "s").field("lost", FieldType::u32, "").field("seq", FieldType::u16, "");
    return s;
}

std::unique_ptr<Segment> make_segment(const std::string& name, const Schema& s) {
    auto seg = Segment::create(name, s);
    if (!seg) print_error("create failed: %s\n", seg.error().c_str());
    assert_true(static_cast<bool>(seg));
    return std::move(seg).value();
}

}  // namespace

static void schema_round_trip(void**) {
    const std::string name = unique_name("rt");
    const Schema s = two_channel_schema();
    auto seg = make_segment(name, s);
    auto r = SegmentReader::open(name);
    assert_true(static_cast<bool>(r));
    const SegmentInfo& info = r.value().info();
    assert_string_equal(info.name.c_str(), name.c_str());
    assert_int_equal(info.version, 1);
    assert_int_equal(info.writer_pid, getpid());
    assert_int_equal(info.total_bytes, seg->bytes());
    assert_int_equal(info.channels.size(), 2);
    for (std::size_t i = 0; i < 2; ++i) {
        ChannelSpec expect = s.channels()[i];
        expect.sample_bytes = expect.effective_sample_bytes();  // the segment always states it
        assert_true(info.channels[i] == expect);
    }
    assert_int_equal(info.channels[0].sample_bytes, sizeof(HandSample));
    assert_int_equal(info.channels[1].sample_bytes, 16);  // f64 @0, u32 @8, u16 @12 -> 14 -> 16
    assert_int_equal(info.channels[1].find("seq")->offset, 12);
    assert_true(r.value().writer_state() == WriterState::live);
}

static void reader_decodes_by_name_only(void**) {
    const std::string name = unique_name("dec");
    auto seg = make_segment(name, two_channel_schema());
    auto hand = seg->writer("hand");
    assert_true(static_cast<bool>(hand));
    auto r = SegmentReader::open(name);
    assert_true(static_cast<bool>(r));
    auto cur = r.value().cursor("hand", ChannelCursor::Start::oldest);
    assert_true(static_cast<bool>(cur));
    const HandSample in{-0.125, 1.5f, -42, (1ull << 60) + 3, 1, -300};
    assert_true(hand.value().write_as(in));
    // From here on only the decoded layout is used: field names, types and offsets.
    const ChannelSpec& spec = cur.value().spec();
    std::vector<std::byte> buf(spec.effective_sample_bytes());
    assert_true(cur.value().next(buf.data()) == ChannelCursor::Poll::sample);
    char text[64];
    const auto field = [&](const char* n) {
        const FieldSpec* f = spec.find(n);
        assert_non_null(f);
        format_field(*f, buf.data(), text, sizeof text);
        return field_value(*f, buf.data());
    };
    assert_true(field("torque_f1") == -0.125);
    assert_string_equal(text, "-0.125");
    assert_true(field("angle_f2") == 1.5);
    assert_true(field("status") == -42.0);
    field("tick");
    assert_string_equal(text, "1152921504606846979");  // exact, beyond double precision
    assert_true(field("contact") == 1.0);
    assert_true(field("raw") == -300.0);
    assert_string_equal(spec.find("torque_f1")->unit.c_str(), "N*m");
    assert_true(cur.value().next(buf.data()) == ChannelCursor::Poll::empty);
    // Wrong-size typed write: refused and counted, nothing published.
    assert_false(hand.value().write_as(std::uint32_t{7}));
    assert_int_equal(hand.value().size_mismatches(), 1);
    assert_int_equal(cur.value().written(), 1);
}

static void slow_reader_counts_lost_samples(void**) {
    const std::string name = unique_name("lost");
    auto seg = make_segment(name, two_channel_schema());
    auto link = std::move(seg->writer("link")).value();  // capacity 8
    auto r = SegmentReader::open(name);
    assert_true(static_cast<bool>(r));
    auto oldest = r.value().cursor(1, ChannelCursor::Start::oldest);
    struct Link {
        double rtt;
        std::uint32_t lost;
        std::uint16_t seq;
        std::uint16_t pad;
    };
    for (std::uint32_t i = 0; i < 29; ++i) link.write_as(Link{i * 1e-3, i, static_cast<std::uint16_t>(i), 0});
    Link out{};
    // The ring holds samples 21..28; 0..20 were overwritten before this reader looked.
    for (std::uint32_t want = 21; want < 29; ++want) {
        assert_true(oldest.next(&out) == ChannelCursor::Poll::sample);
        assert_int_equal(out.lost, want);
    }
    assert_int_equal(oldest.lost(), 21);
    assert_int_equal(oldest.delivered(), 8);
    assert_true(oldest.next(&out) == ChannelCursor::Poll::empty);
    auto latest = r.value().cursor(1, ChannelCursor::Start::latest);
    assert_true(latest.next(&out) == ChannelCursor::Poll::empty);  // starts after sample 28
    for (std::uint32_t i = 29; i < 32; ++i) link.write_as(Link{0, i, 0, 0});
    for (std::uint32_t want = 29; want < 32; ++want) {
        assert_true(oldest.next(&out) == ChannelCursor::Poll::sample);
        assert_int_equal(out.lost, want);
    }
    assert_int_equal(oldest.lost(), 21);  // kept up: nothing more lost
    // A cursor opened at the latest sample saw the 32 - 29 = 3 new ones.
    assert_int_equal(latest.lost(), 0);
    for (int i = 0; i < 3; ++i) assert_true(latest.next(&out) == ChannelCursor::Poll::sample);
    assert_true(latest.next(&out) == ChannelCursor::Poll::empty);
}

static void writer_hot_path_allocates_nothing(void**) {
    const char* why = nullptr;
    if (!teleop::test::alloc_counter_start(&why)) {
        print_error("alloc counter unavailable: %s\n", why ? why : "?");
        fail();
    }
    const std::string name = unique_name("alloc");
    auto seg = make_segment(name, two_channel_schema());
    auto hand = std::move(seg->writer("hand")).value();
    auto r = SegmentReader::open(name);
    auto cur = r.value().cursor(0, ChannelCursor::Start::oldest);
    HandSample s{}, out{};
    const auto before = teleop::test::alloc_counts();
    for (std::uint64_t i = 0; i < 10000; ++i) {
        s.tick = i;
        hand.write(&s);
        if (i % 7 == 0) (void)cur.next(&out);  // the reader's poll is allocation-free as well
    }
    const auto after = teleop::test::alloc_counts();
    assert_int_equal(after.allocations - before.allocations, 0);
    assert_int_equal(after.frees - before.frees, 0);
    assert_int_equal(hand.written(), 10000);
}

static void schema_errors_are_specific(void**) {
    const auto err = [](const Schema& s) {
        auto seg = Segment::create(unique_name("bad"), s);
        assert_false(static_cast<bool>(seg));
        return seg.error();
    };
    Schema none;
    assert_non_null(strstr(err(none).c_str(), "no channels"));
    Schema cap;
    cap.channel("a", 1, 1000).field("x", FieldType::f64, "m");
    assert_non_null(strstr(err(cap).c_str(), "capacity 1000 must be a power of two"));
    Schema dup;
    dup.channel("a", 1, 4).field("x", FieldType::f64, "m").field("x", FieldType::f64, "m");
    assert_non_null(strstr(err(dup).c_str(), "field 'x': declared twice"));
    Schema outside;
    outside.channel("a", 1, 4).field_at("x", FieldType::f64, "m", 4).sample_size(8);
    assert_non_null(strstr(err(outside).c_str(), "bytes [4, 12) lie outside the 8-byte sample"));
    Schema badname;
    badname.channel("a b", 1, 4).field("x", FieldType::f64, "m");
    assert_non_null(strstr(err(badname).c_str(), "name must be"));
    auto bad = Segment::create("no/slash", two_channel_schema());
    assert_non_null(strstr(bad.error().c_str(), "is invalid"));
}

static void one_writer_per_channel_and_name(void**) {
    const std::string name = unique_name("once");
    auto seg = make_segment(name, two_channel_schema());
    assert_true(static_cast<bool>(seg->writer("hand")));
    auto again = seg->writer("hand");
    assert_false(static_cast<bool>(again));
    assert_non_null(strstr(again.error().c_str(), "already has its writer"));
    assert_non_null(strstr(seg->writer("nope").error().c_str(), "has no telemetry channel 'nope'"));
    auto twin = Segment::create(name, two_channel_schema());
    assert_false(static_cast<bool>(twin));
    assert_non_null(strstr(twin.error().c_str(), "in use by running writer pid"));
}

static void clean_exit_removes_segment(void**) {
    const std::string name = unique_name("exit");
    auto seg = make_segment(name, two_channel_schema());
    auto r = SegmentReader::open(name);
    assert_true(test::segment_exists(name));
    seg.reset();
    assert_false(test::segment_exists(name));
    assert_true(r.value().writer_state() == WriterState::closed);  // the open mapping stays readable
    auto gone = SegmentReader::open(name);
    assert_false(static_cast<bool>(gone));
    assert_non_null(strstr(gone.error().c_str(), "does not exist"));
}

static void crashed_writer_leaves_stale_segment_that_is_replaced(void**) {
    const std::string name = unique_name("crash");
    const pid_t child = fork();
    if (child == 0) {
        auto seg = Segment::create(name, two_channel_schema());
        if (!seg) _exit(1);
        auto w = std::move(seg.value()->writer("link")).value();
        const std::uint64_t sample[2] = {0, 5};
        w.write(sample);
        _exit(0);  // no destructors: what a crash leaves behind
    }
    int status = 0;
    waitpid(child, &status, 0);
    assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    assert_true(test::segment_exists(name));
    auto r = SegmentReader::open(name);
    assert_true(static_cast<bool>(r));
    assert_true(r.value().writer_state() == WriterState::dead);
    assert_int_equal(r.value().cursor(1).written(), 1);  // its data is still readable
    bool listed = false;
    for (const SegmentListing& l : list_segments()) {
        if (l.name == name) listed = l.error.empty() && l.state == WriterState::dead;
    }
    assert_true(listed);
    auto seg = Segment::create(name, two_channel_schema());  // replaces the stale file
    assert_true(static_cast<bool>(seg));
    assert_true(r.value().writer_state() == WriterState::replaced);
    auto fresh = SegmentReader::open(name);
    assert_int_equal(fresh.value().info().writer_pid, getpid());
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(schema_round_trip),
        cmocka_unit_test(reader_decodes_by_name_only),
        cmocka_unit_test(slow_reader_counts_lost_samples),
        cmocka_unit_test(writer_hot_path_allocates_nothing),
        cmocka_unit_test(schema_errors_are_specific),
        cmocka_unit_test(one_writer_per_channel_and_name),
        cmocka_unit_test(clean_exit_removes_segment),
        cmocka_unit_test(crashed_writer_leaves_stale_segment_that_is_replaced),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
