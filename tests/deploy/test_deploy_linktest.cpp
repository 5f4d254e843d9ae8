// teleop-linktest, the link between the two boxes without devices (docs/deploy.md step 8): over
// loopback the pair passes with its RTT, loss and window figures printed; a master without a slave
// fails, saying why; a run that misses more cycles than link.lost_after in a row fails.
#include <csignal>
#include <ctime>
#include <cstring>
#include <string>
#include <unistd.h>

#include "tests/system/sys_files.hpp"
#include "tests/support/ports.hpp"
#include "tests/support/wait.hpp"
#include "tools/common/child.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop;

namespace {

struct Pair {
    sys_test::Scratch s;
    std::string mc, sc;
    explicit Pair(const std::string& extra = "") {
        const std::vector<std::uint16_t> p = test::free_udp_ports(2);
        if (p.empty()) fail_msg("no free UDP ports");
        const std::string tag = std::to_string(getpid());
        sc = s.write("slave.toml", sys_test::box_config("slave", "127.0.0.1", p[1], "127.0.0.1", p[0], "lt-s-" + tag, "") + extra);
        mc = s.write("master.toml", sys_test::box_config("master", "127.0.0.1", p[0], "127.0.0.1", p[1], "lt-m-" + tag, "") + extra);
    }
    tools::Child start(const std::string& cfg, const std::string& log, const std::string& seconds) const {
        std::string err;
        return tools::spawn(log, {sys_test::bin("teleop-linktest"), "--config", cfg, "--duration", seconds, "--connect-timeout", "20"},
                            s.dir + "/" + log, &err);
    }
};

void pair_over_loopback_passes(void**) {
    Pair p;
    tools::Child slave = p.start(p.sc, "slave.log", "3");
    tools::Child master = p.start(p.mc, "master.log", "3");
    const bool m = tools::wait_for(master, 40), s = tools::wait_for(slave, 40);
    const std::string ml = p.s.read("master.log");
    std::printf("master:\n%s\nslave:\n%s\n", ml.c_str(), p.s.read("slave.log").c_str());
    assert_true(m && s);
    for (const char* line : {"session up", "rtt us: n ", "p50 ", "p99 ", "max ", "loss ", "success rate over 100-cycle windows: worst ",
                             "verdict: PASS", "link.lost_after = 250"})
        if (!strstr(ml.c_str(), line)) fail_msg("master output lacks \"%s\"", line);
    assert_int_equal(master.status, 0);
    assert_int_equal(slave.status, 0);
}

void master_alone_fails_saying_why(void**) {
    Pair p;
    std::string err;
    tools::Child master = tools::spawn("m", {sys_test::bin("teleop-linktest"), "--config", p.mc, "--duration", "1",
                                             "--connect-timeout", "1"}, p.s.dir + "/master.log", &err);
    assert_true(tools::wait_for(master, 20));
    assert_int_equal(master.status, 1);
    assert_non_null(strstr(p.s.read("master.log").c_str(), "FAIL: no session with 127.0.0.1:"));
}

// The slave frozen for 300 ms mid-run: far more than lost_after = 250 cycles of silence.
void a_silence_longer_than_lost_after_fails(void**) {
    Pair p;
    tools::Child slave = p.start(p.sc, "slave.log", "4");
    tools::Child master = p.start(p.mc, "master.log", "4");
    assert_true(test::wait_until([&] { return strstr(p.s.read("master.log").c_str(), "session up") != nullptr; }, 20.0));
    tools::signal(slave, SIGSTOP);
    const timespec pause{0, 400'000'000};
    nanosleep(&pause, nullptr);  // the fault itself lasts this long; nothing is asserted on time
    tools::signal(slave, SIGCONT);
    const bool m = tools::wait_for(master, 40);
    tools::wait_for(slave, 40);
    const std::string ml = p.s.read("master.log");
    std::printf("master:\n%s\n", ml.c_str());
    assert_true(m);
    assert_int_equal(master.status, 1);
    assert_non_null(strstr(ml.c_str(), "verdict: FAIL"));
}

}  // namespace

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test(pair_over_loopback_passes),
        cmocka_unit_test(master_alone_fails_saying_why),
        cmocka_unit_test(a_silence_longer_than_lost_after_fails),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
