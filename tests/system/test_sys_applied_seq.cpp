// The slave's telemetry names the command it applied each tick: `cmd_seq` (the link's sequence
// number within the session) and `cmd_epoch` (the session's epoch), 0 on a tick that applied none.
// The rt tier's netem judge checks "no stale or out-of-order command applied" from these two
// fields alone (the set-points cannot show it: the guard and the servo lead change them). Both
// boxes in lockstep, read back through the telemetry segment as any reader would: with the
// master's packets reordered, duplicated and lost the applied sequence numbers never go back
// within a session, a cut shows as ticks that apply nothing, and what follows it comes only from
// a newer epoch, its numbers starting again.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "ipc/telemetry_reader.hpp"
#include "ipc/telemetry_writer.hpp"
#include "rt/app/telemetry.hpp"
#include "tests/system/sys_rig.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;

namespace {

// What the slave channel shows, tick by tick, as a telemetry reader sees it.
struct Applied {
    std::uint64_t ticks = 0, applied = 0, advanced = 0, backwards = 0, older_epoch = 0;
    std::uint64_t last_seq = 0, last_epoch = 0;
    std::uint64_t none_run = 0, max_none_run = 0;  // consecutive ticks that applied nothing
    std::uint64_t first_seq_of_new_epoch = 0;
};

struct Reader {
    ipc::SegmentReader seg;
    ipc::ChannelCursor cur;
    const ipc::FieldSpec *seq = nullptr, *epoch = nullptr;
    unsigned char buf[1024]{};

    // Every sample written since the last call; false if the writer overran the reader.
    bool drain(Applied& a) {
        while (cur.next(buf) == ipc::ChannelCursor::Poll::sample) {
            ++a.ticks;
            const auto s = static_cast<std::uint64_t>(ipc::field_value(*seq, buf));
            const auto e = static_cast<std::uint64_t>(ipc::field_value(*epoch, buf));
            if (s == 0) {
                assert_int_equal(e, 0);  // no command, no epoch
                a.max_none_run = ++a.none_run > a.max_none_run ? a.none_run : a.max_none_run;
                continue;
            }
            a.none_run = 0;
            ++a.applied;
            if (e < a.last_epoch) ++a.older_epoch;
            else if (e > a.last_epoch) {
                if (a.last_epoch != 0 && a.first_seq_of_new_epoch == 0) a.first_seq_of_new_epoch = s;
            } else if (s < a.last_seq) ++a.backwards;
            else if (s > a.last_seq) ++a.advanced;
            a.last_seq = s;
            a.last_epoch = e;
        }
        return cur.lost() == 0;
    }
};

const ipc::FieldSpec* field(const ipc::ChannelSpec& c, const char* name) {
    for (const ipc::FieldSpec& f : c.fields)
        if (f.name == name) return &f;
    return nullptr;
}

}  // namespace

static void applied_command_seq_never_goes_back(void**) {
    sys_test::Rig rig;
    assert_true(rig.build(R"(["tennis-ball"])", 1));
    const std::string name = "sys-seq-" + std::to_string(getpid());
    auto seg = ipc::Segment::create(name, app::slave_schema());
    if (!seg) fail_msg("telemetry segment: %s", seg.error().c_str());
    auto control = seg.value()->writer("slave");
    auto link = seg.value()->writer("link");
    assert_true(static_cast<bool>(control) && static_cast<bool>(link));
    rig.slave->control().attach_telemetry(&control.value(), &link.value());

    auto opened = ipc::SegmentReader::open(name);
    if (!opened) fail_msg("reader: %s", opened.error().c_str());
    Reader r{std::move(opened.value()), {}, nullptr, nullptr, {}};
    auto cur = r.seg.cursor("slave", ipc::ChannelCursor::Start::oldest);
    assert_true(static_cast<bool>(cur));
    r.cur = cur.value();
    r.seq = field(r.cur.spec(), "cmd_seq");
    r.epoch = field(r.cur.spec(), "cmd_epoch");
    if (r.seq == nullptr || r.epoch == nullptr) fail_msg("the slave channel publishes no cmd_seq/cmd_epoch");

    // master -> slave: a fifth of the commands overtaken (3 ms late), duplicates, losses
    link::LinkFaults f;
    f.loss = 0.05;
    f.reorder = 0.2;
    f.duplicate = 0.1;
    f.jitter = rt::kMillisecond;
    rig.wire.set_faults_a_to_b(f);
    Applied a;
    for (int i = 0; i < 300; ++i) {  // 3 s
        rig.runner.run_for(10 * rt::kMillisecond);
        assert_true(r.drain(a));
    }
    const link::LinkCounters& c = rig.slave->link().counters();
    std::printf("faulty link: %llu ticks, %llu applied a command (%llu advanced), %llu went back, %llu from an older epoch; "
                "slave late %llu, replayed %llu\n",
                static_cast<unsigned long long>(a.ticks), static_cast<unsigned long long>(a.applied),
                static_cast<unsigned long long>(a.advanced), static_cast<unsigned long long>(a.backwards),
                static_cast<unsigned long long>(a.older_epoch), static_cast<unsigned long long>(c.late.load()),
                static_cast<unsigned long long>(c.drops(link::DropReason::kReplayed)));
    assert_true(c.late.load() > 50);                             // overtaken packets reached the endpoint
    assert_true(c.drops(link::DropReason::kReplayed) > 50);      // and duplicates
    assert_true(a.applied > 1000 && a.advanced > 800);  // the field follows the commands (the operator starts after ~1 s)
    assert_int_equal(a.backwards, 0);
    assert_int_equal(a.older_epoch, 0);
    const std::uint64_t epoch = a.last_epoch;
    assert_int_equal(epoch, rig.slave->link().epoch());

    // a cut: lost after lost_after cycles, then nothing applied until a new handshake
    link::LinkFaults cut;
    cut.loss = 1.0;
    rig.wire.set_faults_a_to_b(cut);
    rig.wire.set_faults_b_to_a(cut);
    for (int i = 0; i < 30; ++i) {
        rig.runner.run_for(10 * rt::kMillisecond);
        assert_true(r.drain(a));
    }
    assert_true(a.none_run >= 250);  // 300 ms cut, lost after 20: nothing applied since
    rig.wire.set_faults_a_to_b({});
    rig.wire.set_faults_b_to_a({});
    for (int i = 0; i < 200 && a.last_epoch == epoch; ++i) {
        rig.runner.run_for(10 * rt::kMillisecond);
        assert_true(r.drain(a));
    }
    std::printf("after the cut: %llu ticks applied nothing; epoch %llu -> %llu, first sequence number %llu\n",
                static_cast<unsigned long long>(a.max_none_run), static_cast<unsigned long long>(epoch),
                static_cast<unsigned long long>(a.last_epoch), static_cast<unsigned long long>(a.first_seq_of_new_epoch));
    assert_true(a.last_epoch > epoch);                                          // only a new session resumed
    assert_true(a.first_seq_of_new_epoch >= 1 && a.first_seq_of_new_epoch < 50);  // its numbers start again
    assert_int_equal(a.backwards, 0);
    assert_int_equal(a.older_epoch, 0);
    rig.slave->control().attach_telemetry(nullptr, nullptr);
}

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(applied_command_seq_never_goes_back)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
