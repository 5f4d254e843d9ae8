// The slave's CAN log as deployed (tools/deploy/slave.toml, docs/deploy.md step 5): one file per
// session named by its number in the series, its start and pid, the oldest removed so that
// can.log_sessions remain (an older teleopd's unnumbered log counts as the oldest), each rotated
// at can.log_max_mb, mode 0640; can.log_sessions = 0 keeps the one appended file. Sessions started
// within one second get their own names and order: no test waits for the clock.
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <dirent.h>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include "tests/system/sys_files.hpp"
#include "tests/support/ports.hpp"
#include "tools/common/child.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop;

namespace {

std::vector<std::string> files(const std::string& dir, const std::string& prefix) {
    std::vector<std::string> out;
    if (DIR* d = opendir(dir.c_str())) {
        while (const dirent* e = readdir(d))
            if (std::strncmp(e->d_name, prefix.c_str(), prefix.size()) == 0) out.push_back(e->d_name);
        closedir(d);
    }
    return out;
}

// A lone emulated slave for `seconds`, logging CAN as `can`.
std::string run_slave(const sys_test::Scratch& s, const std::string& can, const char* seconds) {
    const std::vector<std::uint16_t> p = test::free_udp_ports(2);
    if (p.empty()) fail_msg("no free UDP ports");
    const std::string cfg = s.write("slave.toml", sys_test::box_config("slave", "127.0.0.1", p[0], "127.0.0.1", p[1],
                                                                      "cl-" + std::to_string(getpid()), "objects = [\"toy-egg\"]") +
                                                      "[can]\n" + can);
    std::string err;
    tools::Child c = tools::spawn("slave", {sys_test::bin("teleopd"), "--config", cfg, "--duration", seconds}, s.dir + "/out.log", &err);
    if (!tools::wait_for(c, 60)) {
        tools::signal(c, SIGKILL);
        tools::wait_for(c, 5);
    }
    const std::string out = s.read("out.log");
    if (c.status != 0) fail_msg("slave exit %d:\n%s", c.status, out.c_str());
    return out;
}

void sessions_are_named_and_the_oldest_removed(void**) {
    sys_test::Scratch s;
    const std::string can = "log_file = \"logs/can.log\"\nlog_sessions = 2\n";
    ::mkdir((s.dir + "/logs").c_str(), 0750);
    s.write("logs/can-notes.txt", "not a log of the series\n");
    const std::string legacy = "can-20200101T000000Z-1.log";  // an older teleopd's name
    s.write("logs/" + legacy, "(0000000000.000000) can0 123#\n");
    std::string first;
    for (int i = 0; i < 3; ++i) {
        const std::string out = run_slave(s, can, "1");
        if (i == 0) first = files(s.dir + "/logs", "can-000001-").at(0);
        if (i == 1) assert_non_null(strstr(out.c_str(), ("removed " + legacy).c_str()));
        if (i == 2) assert_non_null(strstr(out.c_str(), ("removed " + first).c_str()));
    }
    const std::vector<std::string> logs = files(s.dir + "/logs", "can-0");
    assert_int_equal(logs.size(), 2);
    assert_int_equal(files(s.dir + "/logs", "can-000002-").size() + files(s.dir + "/logs", "can-000003-").size(), 2);
    assert_int_equal(files(s.dir + "/logs", legacy).size(), 0);
    for (const std::string& l : logs) {
        assert_true(l.size() > 31 && l[10] == '-' && l[19] == 'T' && l[26] == 'Z' && l.substr(l.size() - 4) == ".log");
        assert_true(l != first);
        struct stat st {};
        assert_int_equal(stat((s.dir + "/logs/" + l).c_str(), &st), 0);
        assert_true(st.st_size > 0);
        assert_int_equal(st.st_mode & 0777, 0640);
    }
    assert_int_equal(files(s.dir + "/logs", "can-notes.txt").size(), 1);  // never anything else
}

void a_session_log_rotates_at_its_cap(void**) {
    sys_test::Scratch s;
    run_slave(s, "log_file = \"can.log\"\nlog_sessions = 1\nlog_max_mb = 1\n", "8");
    std::vector<std::string> logs = files(s.dir, "can-000001-");
    std::printf("%zu files:", logs.size());
    for (const std::string& l : logs) std::printf(" %s", l.c_str());
    std::printf("\n");
    assert_int_equal(logs.size(), 2);  // the session's log and its .1
    for (const std::string& l : logs) {
        struct stat st {};
        stat((s.dir + "/" + l).c_str(), &st);
        if (l.substr(l.size() - 2) == ".1") assert_true(st.st_size >= (1 << 20) && st.st_size < (1 << 20) + (1 << 18));
        // every line whole: the rotation falls between lines
        const std::string text = s.read(l);
        assert_true(!text.empty() && text.back() == '\n' && text.front() == '(');
    }
}

void sessions_zero_keeps_one_appended_file(void**) {
    sys_test::Scratch s;
    run_slave(s, "log_file = \"can.log\"\n", "1");
    const std::size_t after_one = s.read("can.log").size();
    run_slave(s, "log_file = \"can.log\"\n", "1");
    assert_true(after_one > 0 && s.read("can.log").size() > after_one);
    assert_int_equal(files(s.dir, "can-0").size(), 0);
}

// A wall-clock step (docs/faults.md): a log stamped 2099, as if the clock was stepped back since
// it was written, is still the oldest session of the series: numbers, not stamps, order it.
void a_clock_stepped_back_does_not_reorder_the_series(void**) {
    sys_test::Scratch s;
    const std::string future = "can-000005-20991231T235959Z-1.log";
    s.write(future, "(0000000000.000000) can0 123#\n");
    const std::string can = "log_file = \"can.log\"\nlog_sessions = 2\n";
    run_slave(s, can, "0.5");
    assert_int_equal(files(s.dir, "can-000006-").size(), 1);
    const std::string out = run_slave(s, can, "0.5");
    assert_non_null(strstr(out.c_str(), ("removed " + future).c_str()));
    assert_int_equal(files(s.dir, "can-000006-").size() + files(s.dir, "can-000007-").size(), 2);
    assert_int_equal(files(s.dir, "can-0").size(), 2);
}

// Disk full (docs/faults.md): the log's directory is a 64 kB tmpfs, which the ≈ 200 kB/s of CAN
// traffic fills within the first second. The hand runs on, the slave stops cleanly, and the lost
// frames are not silent: a journal line counts them and names the write error.
void a_full_disk_loses_log_lines_loudly_not_the_hand(void**) {
    if (geteuid() != 0) skip();
    sys_test::Scratch s;
    const std::string dir = s.dir + "/full";
    ::mkdir(dir.c_str(), 0750);
    if (std::system(("mount -t tmpfs -o size=64k tmpfs " + dir + " 2>/dev/null").c_str()) != 0) skip();
    const std::string out = run_slave(s, "log_file = \"full/can.log\"\n", "2");
    struct stat st {};
    const int have = stat((dir + "/can.log").c_str(), &st);
    std::system(("umount " + dir).c_str());
    std::printf("%s", out.c_str());
    assert_int_equal(have, 0);
    assert_true(st.st_size > 32 * 1024);  // it took what fitted
    // at once: the failed write; at exit: what the buffer still held
    const char* l = strstr(out.c_str(), "teleopd: CAN log: write failed: No space left on device; ");
    if (l == nullptr) fail_msg("no journal line for the full disk");
    assert_non_null(strstr(l, "; the hand runs on"));
    assert_non_null(strstr(l, " bytes still buffered are lost at exit"));
}

}  // namespace

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test(sessions_are_named_and_the_oldest_removed),
        cmocka_unit_test(a_session_log_rotates_at_its_cap),
        cmocka_unit_test(sessions_zero_keeps_one_appended_file),
        cmocka_unit_test(a_clock_stepped_back_does_not_reorder_the_series),
        cmocka_unit_test(a_full_disk_loses_log_lines_loudly_not_the_hand),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
