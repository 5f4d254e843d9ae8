// What the journal shows (docs/deploy.md): the master's pre-contact started / converged, k_p
// changed, and the key fingerprint at start, as lines of teleopd's own output, from a run of the
// pair over loopback with the scripted operator of Exp. 2 (one object).
#include <csignal>
#include <cstring>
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
    const bool done = tools::wait_for(master, 60);
    tools::signal(slave, SIGTERM);
    const bool stopped = tools::wait_for(slave, 10);
    if (!done) { tools::signal(master, SIGKILL); tools::wait_for(master, 5); }
    const std::string ml = s.read("master.log"), sl = s.read("slave.log");
    std::printf("master:\n%s\nslave:\n%s\n", ml.c_str(), sl.c_str());
    assert_true(done && master.status == 0 && stopped && slave.status == 0);
    for (const char* line : {"teleopd: pre-contact started", "teleopd: pre-contact converged: K_s ",
                             "teleopd: k_p changed: 400 -> ", "key fingerprint "})
        if (!strstr(ml.c_str(), line)) fail_msg("master log lacks \"%s\"", line);
    assert_non_null(strstr(sl.c_str(), "key fingerprint "));
    assert_null(strstr(ml.c_str(), "pre-contact aborted"));
}

}  // namespace

int main() {
    const CMUnitTest tests[] = {cmocka_unit_test(master_journals_the_precontact_and_kp)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
