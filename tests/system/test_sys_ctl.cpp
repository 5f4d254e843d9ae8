// teleop-ctl against a running teleopd pair on loopback: the experimenter's commands change what
// the boxes publish (k_p, pre-contact state, the object the slave's world places), the refusals
// (not this box, wrong state, out of range, unknown command or object, a second writer) change
// nothing, and "stop" stops a box as SIGTERM does. Readiness by polling telemetry, ports ephemeral.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <functional>
#include <string>
#include <vector>

#include "ipc/command_ring.hpp"
#include "ipc/telemetry_reader.hpp"
#include "rt/app/box_commands.hpp"
#include "rt/world/emulated_hand.hpp"
#include "rt/app/telemetry.hpp"
#include "tests/support/objects_file.hpp"
#include "tests/system/sys_files.hpp"
#include "tools/common/child.hpp"
#include "tests/support/ports.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop;
using sys_test::Scratch;

namespace {

// The boxes a test started: a failed assertion leaves the test by longjmp, so the teardown,
// not a destructor, stops whatever still runs.
std::vector<pid_t> g_boxes;

tools::Child box(const Scratch& s, const char* name, const std::vector<std::string>& argv) {
    std::string err;
    tools::Child c = tools::spawn(name, argv, s.dir + "/" + name + ".log", &err);
    if (c.pid < 0) fail_msg("%s", err.c_str());
    g_boxes.push_back(c.pid);
    return c;
}

int stop_boxes(void**) {
    for (pid_t p : g_boxes) {
        // 0: still running (ours, unreaped); a reaped one is ECHILD and is left alone
        if (waitpid(p, nullptr, WNOHANG) == 0) {
            tools::Child c;
            c.pid = p;
            tools::signal(c, SIGINT);  // the safe stop removes its segments
            if (!tools::wait_for(c, 10)) {
                tools::signal(c, SIGKILL);
                tools::wait_for(c, 5);
            }
        }
    }
    g_boxes.clear();
    return 0;
}

struct Ctl {
    int code = -1;
    std::string out;
};

Ctl ctl(const Scratch& s, const std::string& segment, const std::vector<std::string>& args) {
    std::vector<std::string> argv{sys_test::bin("teleop-ctl"), "--segment", segment, "--timeout", "10"};
    argv.insert(argv.end(), args.begin(), args.end());
    std::string err;
    tools::Child c = tools::spawn("teleop-ctl", argv, s.dir + "/ctl.log", &err);
    if (c.pid < 0) fail_msg("%s", err.c_str());
    if (!tools::wait_for(c, 20)) {
        tools::signal(c, SIGKILL);
        tools::wait_for(c, 5);
        fail_msg("teleop-ctl %s did not exit", args[0].c_str());
    }
    Ctl r{c.status, s.read("ctl.log")};
    std::printf("$ teleop-ctl --segment %s", segment.c_str());
    for (const std::string& a : args) std::printf(" %s", a.c_str());
    std::printf("   -> exit %d\n%s", r.code, r.out.c_str());
    return r;
}

void expect(const Ctl& r, int code, const char* text) {
    if (r.code != code || r.out.find(text) == std::string::npos)
        fail_msg("wanted exit %d and \"%s\", got exit %d:\n%s", code, text, r.code, r.out.c_str());
}

// Polls the master's 1 kHz channel until `want` holds for its newest sample (bounded: 30 s).
bool master_shows(const std::string& segment, const std::function<bool(const app::MasterSample&)>& want) {
    const timespec pause{0, 5'000'000};
    auto r = ipc::SegmentReader::open(segment);
    for (int i = 0; i < 2000 && !r; ++i) {  // the file exists before its header is complete
        nanosleep(&pause, nullptr);
        r = ipc::SegmentReader::open(segment);
    }
    if (!r) fail_msg("%s", r.error().c_str());
    auto c = r.value().cursor("master");
    if (!c) fail_msg("%s", c.error().c_str());
    for (int i = 0; i < 6000; ++i) {
        app::MasterSample m{}, last{};
        bool got = false;
        while (c.value().next(&m) == ipc::ChannelCursor::Poll::sample) {
            last = m;
            got = true;
        }
        if (got && want(last)) return true;
        nanosleep(&pause, nullptr);
    }
    return false;
}

// Ready for commands: teleopd makes its command segment after its telemetry is complete.
void wait_commands(const std::string& segment) {
    const timespec pause{0, 5'000'000};
    for (int i = 0; i < 4000; ++i) {
        if (ipc::CommandWriter::open(segment)) return;  // the lock goes with it
        nanosleep(&pause, nullptr);
    }
    fail_msg("no command segment for %s within 20 s", segment.c_str());
}

bool near(double a, double b) { return a > b - 1e-6 && a < b + 1e-6; }

}  // namespace

static void teleop_ctl_drives_a_running_pair(void**) {
    Scratch s;
    const std::string tag = std::to_string(getpid());
    const std::string seg_s = "ctl-s-" + tag, seg_m = "ctl-m-" + tag;
    const std::vector<std::uint16_t> ports = test::free_udp_ports(2);
    if (ports.empty()) fail_msg("cannot get an ephemeral UDP port");
    const int port_m = ports[0], port_s = ports[1];
    const std::string sc = s.write("slave.toml", sys_test::box_config("slave", "127.0.0.1", port_s, "127.0.0.1", port_m,
                                                                     seg_s, "objects = [\"ocean-ball\"]"));
    tools::Child slave = box(s, "slave", {sys_test::bin("teleopd"), "--config", sc, "--duration", "120"});
    assert_true(tools::wait_for_segment(seg_s, 20, slave));
    wait_commands(seg_s);

    // the slave box: the world takes the object; what is the master's is refused
    expect(ctl(s, seg_s, {"object", "tennis-ball"}), 0, "placed next #3");
    expect(ctl(s, seg_s, {"object", "rubber-duck"}), 1, "refused: unknown object");
    expect(ctl(s, seg_s, {"precontact"}), 1, "refused: not this box");
    expect(ctl(s, seg_s, {"status"}), 0, "placed next #3");  // the refusals changed nothing

    // a master without a scripted operator: the experimenter's commands alone
    const std::string mc = s.write("master.toml", sys_test::box_config("master", "127.0.0.1", port_m, "127.0.0.1", port_s,
                                                                      seg_m, "seed = 1"));
    tools::Child master = box(s, "master", {sys_test::bin("teleopd"), "--config", mc, "--duration", "120"});
    assert_true(tools::wait_for_segment(seg_m, 20, master));
    wait_commands(seg_m);
    assert_true(master_shows(seg_m, [](const app::MasterSample& m) { return m.link_up == 1; }));

    expect(ctl(s, seg_m, {"object", "tennis-ball"}), 1, "refused: not this box");
    expect(ctl(s, seg_m, {"kp", "440"}), 1, "send `mapping constant` first");  // variable mapping
    expect(ctl(s, seg_m, {"mapping", "constant"}), 0, "constant mapping, k_p target 400 deg/m");
    expect(ctl(s, seg_m, {"kp", "440"}), 0, "k_p target 440 deg/m");
    assert_true(master_shows(seg_m, [](const app::MasterSample& m) { return near(m.k_p_deg_per_m, 440.0); }));
    const Ctl big = ctl(s, seg_m, {"kp", "1e6"});
    expect(big, 1, "refused: out of range: kp 1e+06 deg/m");
    expect(big, 1, "k_p must be within the config's [100, 1200] deg/m");
    expect(ctl(s, seg_m, {"status"}), 0, "k_p target 440 deg/m");
    expect(ctl(s, seg_m, {"frobnicate"}), 64, "unknown command 'frobnicate'");

    expect(ctl(s, seg_m, {"precontact"}), 0, "accepted precontact");
    assert_true(master_shows(seg_m, [](const app::MasterSample& m) { return m.precontact == 1; }));  // approach
    expect(ctl(s, seg_m, {"precontact"}), 1, "a pre-contact is already running (state approach)");
    // the constant mapping's k_p stands through the pre-contact
    assert_true(master_shows(seg_m, [](const app::MasterSample& m) { return near(m.k_p_deg_per_m, 440.0); }));

    {  // a second writer: refused, naming the holder
        auto held = ipc::CommandWriter::open(seg_m);
        assert_true(static_cast<bool>(held));
        expect(ctl(s, seg_m, {"status"}), 2, ("held by another writer (pid " + std::to_string(getpid()) + ")").c_str());
    }
    expect(ctl(s, seg_m, {"mapping", "variable"}), 0, "variable mapping");
    expect(ctl(s, seg_m, {"mapping", "constant"}), 0, "k_p target 400 deg/m");
    assert_true(master_shows(seg_m, [](const app::MasterSample& m) { return near(m.k_p_deg_per_m, 400.0); }));

    // stop: the safe stop of SIGTERM, exit 0
    expect(ctl(s, seg_m, {"stop"}), 0, "accepted stop");
    assert_true(tools::wait_for(master, 20));
    assert_int_equal(master.status, 0);
    assert_non_null(strstr(s.read("master.log").c_str(), "teleopd: stop command, stopping safely"));
    expect(ctl(s, seg_m, {"status"}), 3, "does not exist");  // no teleopd any more

    // the object command at work: a scripted trial against the same slave; its world places the
    // tennis ball, not the list's ocean ball
    const std::string mc2 = s.write("master2.toml", sys_test::box_config("master", "127.0.0.1", port_m, "127.0.0.1", port_s,
                                                                        seg_m, "operator = \"exp2\"\ntrials = 1"));
    tools::Child trial = box(s, "master2", {sys_test::bin("teleopd"), "--config", mc2, "--duration", "90"});
    const bool done = tools::wait_for(trial, 100);
    if (!done) { tools::signal(trial, SIGKILL); tools::wait_for(trial, 5); }
    std::printf("master2:\n%s\n", s.read("master2.log").c_str());
    assert_true(done && trial.status == 0);
    expect(ctl(s, seg_s, {"status"}), 0, "object in the hand #3, placed next (the trial list's)");
    expect(ctl(s, seg_s, {"stop"}), 0, "accepted stop");
    assert_true(tools::wait_for(slave, 20));
    std::printf("slave:\n%s\nmaster:\n%s\n", s.read("slave.log").c_str(), s.read("master.log").c_str());
    assert_int_equal(slave.status, 0);
}

// The same handlers in process: the rig's slave (no world) refuses objects, and a chosen object
// takes the place of the list's next one only, the list going on after it.
static void the_world_places_a_chosen_object_once(void**) {
    using ipc::command::Kind;
    using ipc::command::Reason;
    ipc::command::CommandRecord r{};
    ipc::CommandState ack{};
    app::SlaveCommands rig(nullptr);
    r.kind = static_cast<std::uint32_t>(Kind::object);
    std::strcpy(r.object, "tennis-ball");
    assert_int_equal(static_cast<int>(rig.handle(r, ack)), static_cast<int>(Reason::no_world));
    r.kind = static_cast<std::uint32_t>(Kind::kp);
    assert_int_equal(static_cast<int>(rig.handle(r, ack)), static_cast<int>(Reason::not_this_box));
    r.kind = static_cast<std::uint32_t>(Kind::stop);
    assert_false(rig.stop_requested());
    assert_int_equal(static_cast<int>(rig.handle(r, ack)), static_cast<int>(Reason::accepted));
    assert_true(rig.stop_requested());

    const hand_emu::ObjectTable& objects = test::objects();
    const std::uint32_t ocean = objects.id_of(objects.find("ocean-ball")), egg = objects.id_of(objects.find("toy-egg")),
                        tennis = objects.id_of(objects.find("tennis-ball"));
    world::EmulatedHand world(hand_emu::HandEmuConfig{}, objects, {ocean, egg});
    app::SlaveCommands slave(&world);
    r.kind = static_cast<std::uint32_t>(Kind::object);
    std::strcpy(r.object, "rubber-duck");
    assert_int_equal(static_cast<int>(slave.handle(r, ack)), static_cast<int>(Reason::unknown_object));
    assert_int_equal(ack.next_object, 0);
    std::strcpy(r.object, "tennis-ball");
    assert_int_equal(static_cast<int>(slave.handle(r, ack)), static_cast<int>(Reason::accepted));
    assert_int_equal(ack.next_object, tennis);
    world.place(1);
    assert_int_equal(world.object(), tennis);  // instead of the ocean ball
    world.place(1);  // the same placement again changes nothing
    assert_int_equal(world.object(), tennis);
    world.place(2);
    assert_int_equal(world.object(), egg);  // the list goes on
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_world_places_a_chosen_object_once),
        cmocka_unit_test_teardown(teleop_ctl_drives_a_running_pair, stop_boxes),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
