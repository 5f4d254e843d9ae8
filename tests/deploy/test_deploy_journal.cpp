// What the journal shows (docs/deploy.md): the master's pre-contact started / converged, k_p
// changed, and the key fingerprint at start, as lines of teleopd's own output, from a run of the
// pair over loopback with the scripted operator of Exp. 2 (one object). The same run's recordings
// (teleop-telemetry --csv of each box) carry the wall clock and the session id, the same on both;
// the live view (--watch) names the loops and the pre-contact state instead of showing codes.
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <sstream>
#include <string>
#include <unistd.h>

#include "tests/system/sys_files.hpp"
#include "tests/support/ports.hpp"
#include "tools/common/child.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop;

namespace {

void master_journals_the_precontact_and_kp(void**) {
    sys_test::Scratch s;
    const std::vector<std::uint16_t> p = test::free_udp_ports(2);
    if (p.empty()) fail_msg("no free UDP ports");
    const std::string tag = std::to_string(getpid());
    const std::string sc = s.write("slave.toml", sys_test::box_config("slave", "127.0.0.1", p[1], "127.0.0.1", p[0],
                                                                     "jr-s-" + tag, "objects = [\"tennis-ball\"]"));
    const std::string mc = s.write("master.toml", sys_test::box_config("master", "127.0.0.1", p[0], "127.0.0.1", p[1],
                                                                      "jr-m-" + tag, "operator = \"exp2\"\ntrials = 1"));
    std::string err;
    tools::Child slave = tools::spawn("slave", {sys_test::bin("teleopd"), "--config", sc, "--duration", "60"},
                                      s.dir + "/slave.log", &err);
    assert_true(tools::wait_for_segment("jr-s-" + tag, 20, slave));
    tools::Child master = tools::spawn("master", {sys_test::bin("teleopd"), "--config", mc, "--duration", "60"},
                                       s.dir + "/master.log", &err);
    assert_true(tools::wait_for_segment("jr-m-" + tag, 20, master));
    // each recorder drains its segment and stops when its writer is gone
    tools::Child rec_s = tools::spawn("rec-s", {sys_test::bin("teleop-telemetry"), "--csv", "jr-s-" + tag, "--channel", "slave",
                                                "--from-oldest"}, s.dir + "/slave.csv", &err);
    tools::Child rec_m = tools::spawn("rec-m", {sys_test::bin("teleop-telemetry"), "--csv", "jr-m-" + tag, "--channel", "master",
                                                "--from-oldest"}, s.dir + "/master.csv", &err);
    tools::Child watch_m = tools::spawn("watch-m", {sys_test::bin("teleop-telemetry"), "--watch", "jr-m-" + tag, "--duration",
                                                    "1.2", "--interval", "400"}, s.dir + "/watch-m.txt", &err);
    tools::Child watch_s = tools::spawn("watch-s", {sys_test::bin("teleop-telemetry"), "--watch", "jr-s-" + tag, "--duration",
                                                    "1.2", "--interval", "400"}, s.dir + "/watch-s.txt", &err);
    const bool done = tools::wait_for(master, 60);
    tools::wait_for(watch_m, 20);
    tools::wait_for(watch_s, 20);
    tools::signal(slave, SIGTERM);
    const bool stopped = tools::wait_for(slave, 10);
    if (!done) { tools::signal(master, SIGKILL); tools::wait_for(master, 5); }
    tools::wait_for(rec_m, 20);
    tools::wait_for(rec_s, 20);
    const std::string ml = s.read("master.log"), sl = s.read("slave.log");
    std::printf("master:\n%s\nslave:\n%s\n", ml.c_str(), sl.c_str());
    assert_true(done && master.status == 0 && stopped && slave.status == 0);
    for (const char* line : {"teleopd: pre-contact started", "teleopd: pre-contact converged: K_s ",
                             "teleopd: k_p changed: 400 -> ", "key fingerprint "})
        if (!strstr(ml.c_str(), line)) fail_msg("master log lacks \"%s\"", line);
    assert_non_null(strstr(sl.c_str(), "key fingerprint "));
    assert_null(strstr(ml.c_str(), "pre-contact aborted"));

    // the live view: loops by name (rt/app/loop_names.hpp), the pre-contact state by name
    const std::string wm = s.read("watch-m.txt"), ws = s.read("watch-s.txt");
    for (const char* want : {"(falcon-io)", "(master-link)", "(supervisor)", "(chores)"})
        if (!strstr(wm.c_str(), want)) fail_msg("teleop-telemetry --watch of the master lacks %s:\n%s", want, wm.c_str());
    for (const char* want : {"(hand-io)", "(slave-link)", "(estimator)", "(supervisor)"})
        if (!strstr(ws.c_str(), want)) fail_msg("teleop-telemetry --watch of the slave lacks %s:\n%s", want, ws.c_str());
    const std::size_t pc = wm.find("\n  precontact ");
    assert_true(pc != std::string::npos);
    const std::string pc_line = wm.substr(pc + 1, wm.find('\n', pc + 1) - pc - 1);
    if (pc_line.find('(') == std::string::npos) fail_msg("pre-contact state without its name: %s", pc_line.c_str());

    // the recordings line up: wall clock per row, and one session id, the same in both
    const std::string mcsv = s.read("master.csv"), scsv = s.read("slave.csv");
    for (const std::string* csv : {&mcsv, &scsv}) {
        const std::string header = csv->substr(0, csv->find('\n'));
        if (header.find(",wall_ns [ns],session_id") == std::string::npos) fail_msg("header: %s", header.c_str());
    }
    const auto last_row_session = [](const std::string& csv, long long* wall) {
        std::string row;  // the last data row (the recorder's own report lines follow on stderr)
        std::istringstream in(csv);
        for (std::string l; std::getline(in, l);)
            if (!l.empty() && l[0] >= '0' && l[0] <= '9') row = l;
        const std::size_t c2 = row.rfind(','), c1 = row.rfind(',', c2 - 1);
        *wall = std::atoll(row.substr(c1 + 1, c2 - c1 - 1).c_str());
        return std::strtoull(row.substr(c2 + 1).c_str(), nullptr, 10);
    };
    long long mwall = 0, swall = 0;
    const unsigned long long ms = last_row_session(mcsv, &mwall), ss = last_row_session(scsv, &swall);
    std::printf("master last row: wall %lld session %llu; slave: wall %lld session %llu\n", mwall, ms, swall, ss);
    assert_true(ms != 0 && ms == ss);
    const long long now = static_cast<long long>(std::time(nullptr)) * 1'000'000'000LL;
    assert_true(mwall > now - 600'000'000'000LL && mwall <= now + 1'000'000'000LL);
    assert_true(swall > now - 600'000'000'000LL && swall <= now + 1'000'000'000LL);
}

}  // namespace

int main() {
    const CMUnitTest tests[] = {cmocka_unit_test(master_journals_the_precontact_and_kp)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
