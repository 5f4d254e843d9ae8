// The driver's CAN log (HandConfig::can_log_path): every frame of start-up and streaming in
// candump -l format, accepted by can-utils' log2asc line for line, and replayable: the host's
// frames of the log, fed into a fresh emulated hand, take it through the same start-up.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "drivers/barrett/puck.hpp"
#include "drivers/can/replay.hpp"
#include "tests/drivers/barrett/bh_fixture.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/temp_file.hpp"

using namespace teleop;
using namespace teleop::barrett;
using bh_test::Rig;

static void log_written_read_by_log2asc_and_replayed(void**) {
    test::TempFile file("test_bh_canlog");
    assert_true(file.ok());
    const char* path = file.path();
    HandConfig dc;
    dc.can_log_path = path;
    {
        Rig r({}, dc);
        assert_string_equal(r.driver.start().c_str(), "");
        rt::Nanos t = r.bus.now();
        for (int i = 0; i < 100; ++i) {
            r.driver.set_target(0, 0.3);
            r.tick(t += rt::kMillisecond);
            if (i % 50 == 0) r.driver.flush_log();  // outside a tick, as the app's logger thread would
        }
        r.driver.flush_log();
        assert_int_equal(r.driver.counters().log_dropped, 0);
    }
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    int lines = 0;
    std::string host_only;
    for (std::size_t pos = 0; pos < text.size();) {
        const std::size_t end = text.find('\n', pos);
        can::LogEntry e;
        assert_int_equal(can::parse_line(text.data() + pos, end - pos, e), can::ParseStatus::kOk);
        ++lines;
        if (split_id(e.f.id).from == kHostId) host_only += text.substr(pos, end - pos + 1);
        pos = end + 1;
    }
    print_message("%d frames logged\n", lines);
    assert_true(lines > 600);

    // can-utils must read the log: one "Rx" line per frame, exit status 0
    const std::string cmd = std::string("log2asc -I ") + path + " can0 2>&1";
    FILE* p = ::popen(cmd.c_str(), "r");
    assert_non_null(p);
    char buf[256];
    int rx = 0;
    while (std::fgets(buf, sizeof buf, p))
        if (std::strstr(buf, " Rx ")) ++rx;
    const int status = ::pclose(p);
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);  // 127 would mean can-utils is missing: make deps
    assert_int_equal(rx, lines);

    // replay the host's side into a fresh hand
    can::EmuBus bus;
    hand_emu::HandEmu hand(bus, {});
    std::string err;
    auto replay = can::LogReplay::from_text(bus, host_only, &err);
    assert_non_null(replay.get());
    replay->start(0);
    bus.advance_to(20 * rt::kSecond);
    assert_int_equal(replay->sent(), replay->frames());
    for (int d = 0; d < 4; ++d) {
        assert_true(hand.puck(d)->awake());
        assert_int_equal(hand.puck(d)->mode(), Mode::kPid);
        assert_int_equal(hand.puck(d)->counters().ignored_while_silent, 0);
    }
    assert_true(std::abs(hand.truth(0).angle - 0.3) < 0.02);
}

static void unwritable_log_is_a_clear_error(void**) {
    HandConfig dc;
    dc.can_log_path = "/nonexistent-dir/hand.log";
    Rig r({}, dc);
    const std::string err = r.driver.start();
    assert_true(err.find("/nonexistent-dir/hand.log") != std::string::npos);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(log_written_read_by_log2asc_and_replayed),
        cmocka_unit_test(unwritable_log_is_a_clear_error),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
