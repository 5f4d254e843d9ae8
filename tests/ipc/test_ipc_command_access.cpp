// The command channel's local rule (docs/security.md): only teleopd's user and the members of its
// group (`teleop` on the rig) may send a command; any other local user is refused by the kernel
// (the segment's mode 0660), before a byte reaches the box. Tested with real credentials: the box
// runs as an unprivileged uid/gid (the rig's teleop:teleop), an outsider (its own uid and gid, no
// supplementary groups) and a group member (another uid with the box's gid as a supplementary
// group) try CommandWriter in a forked child and teleop-ctl under setpriv. What the box received
// is read from its "command" acknowledgement channel (one sample per record it took). Needs
// root to change credentials (CI runs as root); skipped otherwise.
#include <fcntl.h>
#include <grp.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "ipc/command_drain.hpp"
#include "ipc/command_ring.hpp"
#include "ipc/telemetry_reader.hpp"
#include "ipc/telemetry_writer.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/wait.hpp"

using namespace teleop;
using namespace teleop::ipc;
using namespace teleop::ipc::command;

namespace {

// Numeric ids no account on a build box uses (no passwd entries are needed).
constexpr uid_t kBoxUid = 64970, kOutsiderUid = 64971, kMemberUid = 64972;
constexpr gid_t kTeleopGid = 64970, kOutsiderGid = 64971, kMemberGid = 64972;

std::string g_name;
pid_t g_box = -1;
volatile sig_atomic_t g_stop = 0;

bool become(uid_t uid, gid_t gid, const std::vector<gid_t>& groups) {
    return setgroups(groups.size(), groups.data()) == 0 && setresgid(gid, gid, gid) == 0 &&
           setresuid(uid, uid, uid) == 0;
}

struct Accept final : CommandHandler {
    Reason handle(const CommandRecord& r, ipc::CommandState& state) noexcept override {
        state.box = kBoxMaster;
        return r.kind == static_cast<std::uint32_t>(Kind::status) ? Reason::accepted : Reason::unknown_kind;
    }
};

// The box: teleopd's two segments, created as the unprivileged box user, drained every ms.
[[noreturn]] void run_box() {
    signal(SIGTERM, [](int) { g_stop = 1; });
    if (!become(kBoxUid, kTeleopGid, {})) _exit(10);
    Schema s;
    add_command_channel(s);
    auto seg = Segment::create(g_name, s);
    if (!seg) _exit(11);
    auto acks = seg.value()->writer("command");
    auto ring = CommandRing::create(g_name);
    if (!acks || !ring) _exit(12);
    Accept handler;
    CommandDrain drain(*ring.value(), handler, &acks.value());
    const timespec ms{0, 1'000'000};
    for (rt::Nanos t = 0; !g_stop; t += rt::kMillisecond) {
        drain.drain(t);
        nanosleep(&ms, nullptr);
    }
    _exit(0);  // no destructors: the teardown, as root, removes both files
}

std::uint64_t records_taken() {
    auto r = SegmentReader::open(g_name);
    if (!r) return ~0ull;
    auto c = r.value().cursor("command");
    return c ? c.value().written() : ~0ull;
}

// Runs fn in a child with the given credentials; its exit status (or -1 if it did not exit).
template <class Fn>
int as_user(uid_t uid, gid_t gid, const std::vector<gid_t>& groups, Fn fn) {
    const pid_t p = fork();
    if (p == 0) {
        if (!become(uid, gid, groups)) _exit(99);
        _exit(fn());
    }
    int st = 0;
    if (!test::wait_until([&] { return waitpid(p, &st, WNOHANG) == p; }, 30)) {
        kill(p, SIGKILL);
        waitpid(p, &st, 0);
        return -1;
    }
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

// CommandWriter in a child: 0 if it opened and submitted, 1 if open was refused for permission
// (the message names the mode), 2 for any other refusal.
int try_writer() {
    auto w = CommandWriter::open(g_name);
    if (!w) {
        std::fprintf(stderr, "    CommandWriter::open refused: %s\n", w.error().c_str());
        return w.error().find("permission denied") != std::string::npos ? 1 : 2;
    }
    return w.value().submit(Kind::status) ? 0 : 2;
}

// teleop-ctl under setpriv; its exit status, its output in *out.
int teleop_ctl(const std::vector<std::string>& cred, std::string* out) {
    const std::string log = "/tmp/" + g_name + "-ctl.log";
    std::vector<std::string> args{"/usr/bin/setpriv"};
    args.insert(args.end(), cred.begin(), cred.end());
    for (const char* a : {"build/bin/teleop-ctl", "--segment", g_name.c_str(), "--timeout", "10", "status"}) args.emplace_back(a);
    const pid_t p = fork();
    if (p == 0) {
        const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(fd, 1);
        dup2(fd, 2);
        std::vector<char*> argv;
        for (auto& a : args) argv.push_back(a.data());
        argv.push_back(nullptr);
        execv(argv[0], argv.data());
        _exit(127);
    }
    int st = 0;
    if (!test::wait_until([&] { return waitpid(p, &st, WNOHANG) == p; }, 30)) {
        kill(p, SIGKILL);
        waitpid(p, &st, 0);
    }
    std::ifstream f(log);
    std::stringstream ss;
    ss << f.rdbuf();
    *out = ss.str();
    unlink(log.c_str());
    std::printf("    $ setpriv ... teleop-ctl status -> exit %d: %s", WIFEXITED(st) ? WEXITSTATUS(st) : -1, out->c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

int setup(void**) {
    if (geteuid() != 0) return 0;
    g_name = "acl" + std::to_string(getpid());
    g_box = fork();
    if (g_box == 0) run_box();
    const bool up = test::wait_until([] { return records_taken() == 0 && access(command_segment_path(g_name).c_str(), F_OK) == 0; }, 30);
    return up ? 0 : -1;
}

int teardown(void**) {
    if (g_box > 0) {
        kill(g_box, SIGTERM);
        waitpid(g_box, nullptr, 0);
    }
    if (!g_name.empty()) {
        unlink(command_segment_path(g_name).c_str());
        unlink(("/dev/shm/teleop-" + g_name).c_str());
    }
    return 0;
}

}  // namespace

static void segment_mode_and_owner(void**) {
    if (geteuid() != 0) skip();
    struct stat st {};
    assert_int_equal(stat(command_segment_path(g_name).c_str(), &st), 0);
    assert_int_equal(st.st_mode & 07777, 0660);
    assert_int_equal(st.st_uid, kBoxUid);
    assert_int_equal(st.st_gid, kTeleopGid);
}

// 0 if the box's telemetry opens for reading, 1 if not.
static int try_reader() { return SegmentReader::open(g_name) ? 0 : 1; }

static void an_outsider_cannot_send(void**) {
    if (geteuid() != 0) skip();
    assert_int_equal(as_user(kOutsiderUid, kOutsiderGid, {}, try_writer), 1);
    assert_int_equal(as_user(kOutsiderUid, kOutsiderGid, {}, try_reader), 1);  // telemetry: 0640
    std::string out;
    // teleop-ctl fails closed: it cannot read the box's telemetry (0640) nor write its commands.
    assert_int_not_equal(teleop_ctl({"--reuid=64971", "--regid=64971", "--clear-groups"}, &out), 0);
    assert_true(out.find("permission denied") != std::string::npos);
    // A handshake instead of a pause: the ring is FIFO, so when root's own record has been taken,
    // anything the outsider had managed to publish before it would have been taken too.
    assert_int_equal(try_writer(), 0);
    assert_true(test::wait_until([] { return records_taken() >= 1; }, 30));
    assert_int_equal(records_taken(), 1);
}

static void a_group_member_can_send(void**) {
    if (geteuid() != 0) skip();
    const std::uint64_t before = records_taken();
    assert_int_equal(as_user(kMemberUid, kMemberGid, {kTeleopGid}, try_reader), 0);
    assert_int_equal(as_user(kMemberUid, kMemberGid, {kTeleopGid}, try_writer), 0);
    assert_true(test::wait_until([&] { return records_taken() == before + 1; }, 30));
    std::string out;
    assert_int_equal(teleop_ctl({"--reuid=64972", "--regid=64972", "--groups=64970"}, &out), 0);
    assert_true(out.find("accepted status") != std::string::npos);
    assert_int_equal(records_taken(), before + 2);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(segment_mode_and_owner),
        cmocka_unit_test(an_outsider_cannot_send),
        cmocka_unit_test(a_group_member_can_send),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
