// The command ring between teleop-ctl and a box's control loop: order, wrap-around, full, version
// and layout checks, torn and garbage records refused and counted, one writer at a time (across
// processes, naming the holder), the acknowledgements in telemetry, and a drain that allocates
// nothing.
#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <string>
#include <vector>

#include "ipc/command_drain.hpp"
#include "ipc/command_ring.hpp"
#include "ipc/telemetry_reader.hpp"
#include "tests/ipc/telemetry_test_util.hpp"
#include "tests/support/alloc_interpose.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop::ipc;
using namespace teleop::ipc::command;
using teleop::ipc::test::unique_name;

namespace {

// Maps a command segment read-write, as a broken or foreign writer could.
struct RawMap {
    std::byte* base = nullptr;
    explicit RawMap(const std::string& name) {
        const int fd = shm_open(command_shm_name(name).c_str(), O_RDWR, 0);
        assert_true(fd >= 0);
        void* m = mmap(nullptr, kSegmentBytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
        close(fd);
        assert_true(m != MAP_FAILED);
        base = static_cast<std::byte*>(m);
    }
    ~RawMap() { munmap(base, kSegmentBytes); }
    CommandHeader& header() { return *reinterpret_cast<CommandHeader*>(base); }
    CommandRecord& slot(std::uint64_t n) { return reinterpret_cast<CommandRecord*>(base + kRecordsOffset)[n % kCapacity]; }
    std::uint64_t& head() { return *reinterpret_cast<std::uint64_t*>(base + kHeadOffset); }
};

std::unique_ptr<CommandRing> make_ring(const std::string& name) {
    auto r = CommandRing::create(name);
    if (!r) fail_msg("%s", r.error().c_str());
    return std::move(r).value();
}

CommandWriter open_writer(const std::string& name) {
    auto w = CommandWriter::open(name);
    if (!w) fail_msg("%s", w.error().c_str());
    return std::move(w).value();
}

// Accepts everything but kind none and unknown kinds; remembers what it saw (up to `room`).
struct Recorder final : CommandHandler {
    std::vector<CommandRecord> seen;
    explicit Recorder(std::size_t room) { seen.reserve(room); }
    Reason handle(const CommandRecord& r, CommandState& state) noexcept override {
        state.k_p_deg_per_m = 123.0;
        if (r.kind == 0 || r.kind >= kKinds) return Reason::unknown_kind;
        if (seen.size() < seen.capacity()) seen.push_back(r);
        return Reason::accepted;
    }
};

// A box's side of one ring: the ring, a writer, a handler that records, its drain, and the raw
// map a broken writer would use.
struct DrainRig {
    std::string name;
    std::unique_ptr<CommandRing> ring;
    CommandWriter w;
    Recorder h;
    CommandDrain drain;
    RawMap raw;
    DrainRig(const char* tag, std::size_t room)
        : name(unique_name(tag)), ring(make_ring(name)), w(open_writer(name)), h(room), drain(*ring, h, nullptr), raw(name) {}
};

}  // namespace

static void records_arrive_in_order_with_their_sequence_numbers(void**) {
    const std::string name = unique_name("cmd-order");
    auto ring = make_ring(name);
    CommandWriter w = open_writer(name);
    assert_int_equal(w.owner_pid(), getpid());
    assert_int_equal(w.submit(Kind::precontact).value(), 1);
    assert_int_equal(w.submit(Kind::mapping, kMappingConstant).value(), 2);
    assert_int_equal(w.submit(Kind::kp, 440.0).value(), 3);
    assert_int_equal(w.submit(Kind::object, 0.0, "tennis-ball").value(), 4);
    CommandRecord r;
    const Kind want[] = {Kind::precontact, Kind::mapping, Kind::kp, Kind::object};
    for (std::uint64_t i = 0; i < 4; ++i) {
        assert_true(ring->poll(r) == CommandRing::Poll::record);
        assert_int_equal(r.seq, i + 1);
        assert_int_equal(r.kind, static_cast<std::uint32_t>(want[i]));
    }
    assert_true(ring->poll(r) == CommandRing::Poll::empty);
    // the last one's payload: k_p and the name survive the trip
    assert_string_equal(r.object, "tennis-ball");
    assert_int_equal(ring->malformed(), 0);
}

static void the_ring_wraps_and_refuses_when_full_without_losing_anything(void**) {
    const std::string name = unique_name("cmd-wrap");
    auto ring = make_ring(name);
    CommandWriter w = open_writer(name);
    std::uint64_t next_in = 1, next_out = 1;
    CommandRecord r;
    // batches of every size up to full, so every slot is the first and the last of some batch
    for (std::uint32_t batch = 1; batch <= kCapacity; ++batch) {
        for (std::uint32_t i = 0; i < batch; ++i) {
            auto s = w.submit(Kind::kp, static_cast<double>(next_in));
            assert_true(static_cast<bool>(s));
            assert_int_equal(s.value(), next_in++);
        }
        if (batch == kCapacity) {
            auto full = w.submit(Kind::kp, -1.0);
            assert_false(static_cast<bool>(full));
            assert_non_null(strstr(full.error().c_str(), "is full (16 commands not yet taken)"));
        }
        while (ring->poll(r) == CommandRing::Poll::record) {
            assert_int_equal(r.seq, next_out);
            assert_true(r.value == static_cast<double>(next_out));
            ++next_out;
        }
    }
    assert_int_equal(next_out, next_in);
    assert_true(next_in > 3 * kCapacity);
    assert_true(static_cast<bool>(w.submit(Kind::stop)));  // room again after the refusal
}

static void another_version_or_layout_is_refused_with_its_reason(void**) {
    const std::string name = unique_name("cmd-ver");
    auto ring = make_ring(name);
    {
        RawMap raw(name);
        raw.header().version = 2;
        auto w = CommandWriter::open(name);
        assert_false(static_cast<bool>(w));
        assert_non_null(strstr(w.error().c_str(), "has layout version 2, this tool speaks version 1"));
        raw.header().version = kVersion;
        raw.header().record_bytes = 48;
        w = CommandWriter::open(name);
        assert_non_null(strstr(w.error().c_str(), "inconsistent layout (record 48 bytes"));
        raw.header().record_bytes = sizeof(CommandRecord);
        raw.header().magic = 0x1234;
        w = CommandWriter::open(name);
        assert_non_null(strstr(w.error().c_str(), "bad magic"));
        raw.header().magic = kMagic;
    }
    assert_true(static_cast<bool>(CommandWriter::open(name)));
    auto none = CommandWriter::open(unique_name("cmd-none"));
    assert_false(static_cast<bool>(none));
    assert_non_null(strstr(none.error().c_str(), "is a teleopd with telemetry name"));
}

static void a_segment_whose_teleopd_died_is_stale_and_replaced(void**) {
    const std::string name = unique_name("cmd-stale");
    auto ring = make_ring(name);
    const pid_t child = fork();
    if (child == 0) _exit(0);
    waitpid(child, nullptr, 0);  // a pid that is not running now
    RawMap(name).header().owner_pid = child;
    auto w = CommandWriter::open(name);
    assert_false(static_cast<bool>(w));
    assert_non_null(strstr(w.error().c_str(), "is stale: its teleopd (pid"));
    // a second teleopd of the same name while the first runs is refused; a stale file is replaced
    RawMap(name).header().owner_pid = getpid();
    auto again = CommandRing::create(name);
    assert_false(static_cast<bool>(again));
    assert_non_null(strstr(again.error().c_str(), "in use by running teleopd pid"));
    RawMap(name).header().owner_pid = child;
    auto replaced = CommandRing::create(name);
    assert_true(static_cast<bool>(replaced));
    ring.reset();  // the old owner's destructor must not remove the new file
    assert_true(static_cast<bool>(CommandWriter::open(name)));
}

static void torn_and_garbage_records_are_refused_and_counted(void**) {
    DrainRig box("cmd-torn", 8);
    auto& [name, ring, w, h, drain, raw] = box;

    assert_true(static_cast<bool>(w.submit(Kind::kp, 440.0)));
    raw.slot(0).value = 1e6;  // torn: the payload changed after the check was computed
    assert_true(static_cast<bool>(w.submit(Kind::kp, 450.0)));
    raw.slot(1).seq = 99;  // a record from another lap
    assert_true(static_cast<bool>(w.submit(Kind::kp, 460.0)));  // good
    drain.drain(0);
    assert_int_equal(ring->malformed(), 2);
    assert_int_equal(drain.counters().malformed, 2);
    assert_int_equal(drain.counters().refused, 2);
    assert_int_equal(drain.counters().accepted, 1);
    assert_int_equal(h.seen.size(), 1);
    assert_true(h.seen[0].value == 460.0);  // the damaged ones reached no handler

    // a head no writer could have stored: everything up to it is dropped, once, and counted
    raw.head() += 1000;
    CommandRecord r;
    assert_true(ring->poll(r) == CommandRing::Poll::malformed);
    assert_true(ring->poll(r) == CommandRing::Poll::empty);
    assert_int_equal(ring->malformed(), 3);
    // and the channel works again
    auto s = w.submit(Kind::status);
    assert_true(static_cast<bool>(s));
    assert_true(ring->poll(r) == CommandRing::Poll::record);
    assert_int_equal(r.seq, s.value());
    // an unknown kind is well-formed: the handler refuses it
    drain.drain(0);
    assert_true(static_cast<bool>(w.submit(static_cast<Kind>(42))));
    drain.drain(0);
    assert_int_equal(drain.counters().refused, 3);
}

// fuzz_command's first finding (tests/fuzz/corpus/fuzz_command/regression_unterminated_object.bin): a
// forged record whose check word is right over an object name filling all 32 bytes. The ring used
// to cut the name in place after checking, so the handler got a record its check word no longer
// covered; it is refused as malformed instead, and the channel goes on.
static void a_record_with_an_unterminated_object_name_is_refused(void**) {
    DrainRig box("cmd-name", 4);
    auto& [name, ring, w, h, drain, raw] = box;

    CommandRecord r{};
    r.seq = 1;
    r.kind = static_cast<std::uint32_t>(Kind::object);
    std::memset(r.object, 'x', kObjectNameBytes);  // no NUL anywhere
    r.check = record_check(r);
    raw.slot(0) = r;
    raw.head() = 1;
    drain.drain(0);
    assert_int_equal(h.seen.size(), 0);
    assert_int_equal(ring->malformed(), 1);
    assert_int_equal(drain.counters().refused, 1);

    // a 31-byte name, the longest the writer sends, is well-formed; and the ring goes on
    const std::string longest(kObjectNameBytes - 1, 'y');
    auto s = w.submit(Kind::object, 0.0, longest + "zzz");  // cut to 31 bytes by the writer
    assert_true(static_cast<bool>(s));
    drain.drain(0);
    assert_int_equal(h.seen.size(), 1);
    assert_int_equal(h.seen[0].seq, s.value());
    assert_string_equal(h.seen[0].object, longest.c_str());
    assert_int_equal(h.seen[0].check, record_check(h.seen[0]));
}

static void a_second_writer_is_refused_naming_the_holder(void**) {
    const std::string name = unique_name("cmd-lock");
    auto ring = make_ring(name);
    int to_parent[2], to_child[2];
    assert_int_equal(pipe(to_parent), 0);
    assert_int_equal(pipe(to_child), 0);
    const pid_t child = fork();
    if (child == 0) {  // the first writer, another process; it exits when the parent closes its pipe
        close(to_child[1]);
        auto w = CommandWriter::open(name);
        const char ok = w ? 'y' : 'n';
        (void)!write(to_parent[1], &ok, 1);
        char c;
        (void)!read(to_child[0], &c, 1);
        _exit(0);
    }
    char ok = 0;
    assert_int_equal(read(to_parent[0], &ok, 1), 1);
    assert_int_equal(ok, 'y');
    close(to_child[0]);
    auto second = CommandWriter::open(name);
    if (second) kill(child, SIGKILL);
    assert_false(static_cast<bool>(second));
    const std::string want = "held by another writer (pid " + std::to_string(child) + ")";
    if (second.error().find(want) == std::string::npos) fail_msg("got: %s", second.error().c_str());
    // the holder exits (a crash would do the same): the kernel drops its lock
    assert_int_equal(write(to_child[1], "x", 1), 1);
    waitpid(child, nullptr, 0);
    assert_true(static_cast<bool>(CommandWriter::open(name)));
    // within one process too: the lock is per open, not per process
    CommandWriter first = open_writer(name);
    assert_false(static_cast<bool>(CommandWriter::open(name)));
    for (int fd : {to_parent[0], to_parent[1], to_child[1]}) close(fd);
}

static void acks_go_to_telemetry_at_most_four_per_tick_without_allocating(void**) {
    const std::string name = unique_name("cmd-ack");
    auto ring = make_ring(name);
    Schema schema;
    add_command_channel(schema);
    auto seg = Segment::create(name, schema);
    assert_true(static_cast<bool>(seg));
    ChannelWriter acks = std::move(seg.value()->writer("command")).value();
    auto reader = SegmentReader::open(name);
    assert_true(static_cast<bool>(reader));
    ChannelCursor cur = std::move(reader.value().cursor("command")).value();

    CommandWriter w = open_writer(name);
    for (int i = 0; i < 6; ++i) assert_true(static_cast<bool>(w.submit(i == 5 ? static_cast<Kind>(99) : Kind::kp, 400.0 + i)));
    Recorder h(16);
    CommandDrain drain(*ring, h, &acks);
    const char* why = nullptr;
    if (!teleop::test::alloc_counter_start(&why)) fail_msg("allocation counter inactive: %s", why);
    const auto before = teleop::test::alloc_counts();
    drain.drain(1000);
    const auto after = teleop::test::alloc_counts();
    assert_int_equal(after.allocations - before.allocations, 0);
    assert_int_equal(h.seen.size(), kDrainPerTick);

    CommandAck a;
    for (std::uint64_t i = 1; i <= kDrainPerTick; ++i) {
        assert_true(cur.next(&a) == ChannelCursor::Poll::sample);
        assert_int_equal(a.seq, i);
        assert_int_equal(a.reason, 0);
        assert_int_equal(a.t_ns, 1000);
        assert_true(a.value == 399.0 + static_cast<double>(i));
        assert_true(a.k_p_deg_per_m == 123.0);
        assert_int_equal(a.accepted, i);
    }
    assert_true(cur.next(&a) == ChannelCursor::Poll::empty);
    drain.drain(2000);  // the rest, the unknown kind refused
    assert_true(cur.next(&a) == ChannelCursor::Poll::sample);
    assert_int_equal(a.seq, 5);
    assert_true(cur.next(&a) == ChannelCursor::Poll::sample);
    assert_int_equal(a.seq, 6);
    assert_int_equal(a.reason, static_cast<int>(Reason::unknown_kind));
    assert_int_equal(a.refused, 1);
    assert_string_equal(reason_text(static_cast<Reason>(a.reason)), "refused: unknown command");
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(records_arrive_in_order_with_their_sequence_numbers),
        cmocka_unit_test(the_ring_wraps_and_refuses_when_full_without_losing_anything),
        cmocka_unit_test(another_version_or_layout_is_refused_with_its_reason),
        cmocka_unit_test(a_segment_whose_teleopd_died_is_stale_and_replaced),
        cmocka_unit_test(torn_and_garbage_records_are_refused_and_counted),
        cmocka_unit_test(a_record_with_an_unterminated_object_name_is_refused),
        cmocka_unit_test(a_second_writer_is_refused_naming_the_holder),
        cmocka_unit_test(acks_go_to_telemetry_at_most_four_per_tick_without_allocating),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
