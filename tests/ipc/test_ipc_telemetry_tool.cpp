// teleop-telemetry against live segments of this process: --list, --csv (wide and long rows,
// exact values, lost-sample report), and the errors for a missing or truncated segment, a FIFO or
// a directory under a segment's name.
// Runs build/bin/teleop-telemetry (the Makefile builds it before this suite).
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include "ipc/telemetry_writer.hpp"
#include "tests/ipc/telemetry_test_util.hpp"
// cmocka.h defines fail() and friends as macros: include it after every standard header.
#include "tests/support/cmocka.hpp"

using namespace teleop::ipc;

namespace {

struct Run {
    int status = -1;
    std::string out;  // stdout and stderr together
};

Run tool(const std::string& args) {
    Run r;
    // `timeout`: a tool that blocks (in open() on a FIFO, say) fails the test instead of hanging it
    const std::string cmd = "timeout 20 build/bin/teleop-telemetry " + args + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    if (p == nullptr) return r;
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
    const int st = pclose(p);
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return r;
}

void expect_in(const Run& r, const char* want) {
    if (r.out.find(want) == std::string::npos) {
        print_error("output was:\n%s\nexpected it to contain: '%s'\n", r.out.c_str(), want);
        fail();
    }
}

struct Pose {
    double q;
    std::int64_t tick;
    std::uint32_t flags;
    std::uint32_t pad;
};

}  // namespace

static void list_and_csv_of_a_live_segment(void**) {
    const std::string name = test::unique_name("tool");
    Schema s;
    auto& pose = s.channel("pose", 1000.0, 8);
    TELEOP_TELEMETRY_FIELD(pose, Pose, q, "rad");
    TELEOP_TELEMETRY_FIELD(pose, Pose, tick, "");
    TELEOP_TELEMETRY_FIELD(pose, Pose, flags, "");
    pose.sample_size(sizeof(Pose));
    s.channel("force", 10.0, 4).field("f", FieldType::f32, "N");
    auto seg = Segment::create(name, s);
    assert_true(static_cast<bool>(seg));
    auto w = std::move(seg.value()->writer("pose")).value();
    for (std::int64_t i = 0; i < 20; ++i) w.write_as(Pose{0.25 * static_cast<double>(i), -i, 7, 0});
    auto f = std::move(seg.value()->writer("force")).value();
    const float force = 1.5f;
    f.write(&force);

    Run list = tool("--list");
    assert_int_equal(list.status, 0);
    expect_in(list, name.c_str());
    expect_in(list, "live  [pose force]");

    // The ring holds samples 12..19 (8 slots); a cursor opened at the oldest starts at 12, so
    // 0..11 (gone before it looked) do not count as its losses.
    Run csv = tool("--csv " + name + " --channel pose --from-oldest --samples 3");
    assert_int_equal(csv.status, 0);
    expect_in(csv, "sample,q [rad],tick,flags\n12,3,-12,7\n13,3.25,-13,7\n14,3.5,-14,7\n");
    expect_in(csv, "channel 'pose': 3 samples read, 0 lost");

    Run all = tool("--csv " + name + " --from-oldest --samples 1");
    assert_int_equal(all.status, 0);
    expect_in(all, "channel,sample,field,unit,value\n");
    expect_in(all, "pose,12,q,rad,3\n");
    expect_in(all, "force,0,f,N,1.5\n");
}

static void clear_errors(void**) {
    const std::string missing = test::unique_name("none");
    Run r = tool("--csv " + missing);
    assert_int_equal(r.status, 1);
    expect_in(r, "does not exist: is its writer running?");

    const std::string bad = test::unique_name("short");
    const char junk[40] = "not a segment";
    assert_true(test::write_raw_segment(bad, junk, sizeof junk));
    r = tool("--watch " + bad + " --duration 0.1");
    test::remove_segment(bad);
    assert_int_equal(r.status, 1);
    expect_in(r, "truncated: the file is 40 bytes, smaller than the 128-byte header");

    // a FIFO under a segment's name: named, at once (it used to block in open() for ever)
    const std::string fifo = test::unique_name("fifo");
    test::remove_segment(fifo);
    assert_int_equal(mkfifo(segment_path(fifo).c_str(), 0640), 0);
    r = tool("--csv " + fifo + " --samples 1");
    test::remove_segment(fifo);
    assert_int_equal(r.status, 1);
    expect_in(r, "is a FIFO, not a telemetry segment");
    // a directory is a directory, not "truncated"
    const std::string dir = test::unique_name("dir");
    assert_int_equal(mkdir(segment_path(dir).c_str(), 0750), 0);
    r = tool("--watch " + dir + " --duration 0.1");
    rmdir(segment_path(dir).c_str());
    assert_int_equal(r.status, 1);
    expect_in(r, "is a directory, not a telemetry segment");

    r = tool("--csv");
    assert_int_equal(r.status, 2);
    expect_in(r, "--csv needs a segment name");
    r = tool("--samples 3 --list --bogus");
    assert_int_equal(r.status, 2);
    expect_in(r, "unknown option '--bogus'");
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(list_and_csv_of_a_live_segment),
        cmocka_unit_test(clear_errors),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
