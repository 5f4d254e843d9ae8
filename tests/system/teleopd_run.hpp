// What the teleopd process suites (test_sys_teleopd_*) share: running teleopd and waiting for it,
// readiness by telemetry, a lone slave's config, and the suites' main (instance locks in a
// directory of the run).
#pragma once

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "ipc/telemetry_layout.hpp"
#include "ipc/telemetry_reader.hpp"
#include "ipc/telemetry_writer.hpp"
#include "rt/app/telemetry.hpp"
#include "rt/teleopd/exit_codes.hpp"
#include "tests/system/sys_files.hpp"
#include "tools/common/child.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

namespace sys_test {

using namespace teleop;

// Runs teleopd with `args`, returns its exit code and output.
inline int run_teleopd(const Scratch& s, const std::vector<std::string>& args, std::string* out, double timeout = 20) {
    std::vector<std::string> argv{sys_test::bin("teleopd")};
    for (const std::string& a : args) argv.push_back(a);
    std::string err;
    tools::Child c = tools::spawn("teleopd", argv, s.dir + "/out.log", &err);
    if (c.pid < 0) fail_msg("%s", err.c_str());
    if (!tools::wait_for(c, timeout)) {
        tools::signal(c, SIGKILL);
        tools::wait_for(c, 5);
        fail_msg("teleopd %s did not exit", args.back().c_str());
    }
    *out = s.read("out.log");
    return c.status;
}

inline void expect_config_error(const Scratch& s, const std::string& text, const std::string& message, bool check = false) {
    const std::string path = s.write("bad.toml", text);
    std::string out;
    const int code = check ? run_teleopd(s, {"--check", "--config", path}, &out) : run_teleopd(s, {"--config", path}, &out);
    if (code != teleopd::kConfig || out.find(message) == std::string::npos)
        fail_msg("config:\n%s\nexit %d (want %d), output:\n%s\nwanted: %s", text.c_str(), code, teleopd::kConfig,
                 out.c_str(), message.c_str());
}

// Readiness by telemetry: polls the box's "loops" channel until its first loop has ticked `ticks`
// times (the loops run, start-up is over); false if the box exits or the bound passes.
inline bool wait_for_ticks(const std::string& segment, std::uint64_t ticks, const tools::Child& owner, double timeout_s = 20) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    if (!tools::wait_for_segment(segment, timeout_s, owner)) return false;
    while (std::chrono::steady_clock::now() < end) {
        auto r = ipc::SegmentReader::open(segment);
        if (r) {
            auto c = r.value().cursor("loops", ipc::ChannelCursor::Start::oldest);
            app::LoopsSample s{};
            while (c && c.value().next(&s) == ipc::ChannelCursor::Poll::sample)
                if (s.ticks[0] >= ticks) return true;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
}

inline std::string segment_bytes(const std::string& segment) {
    std::ifstream in(ipc::segment_path(segment), std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    return bytes.str();
}

inline std::size_t count(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
}

// A slave alone (its master never comes): emulated hand, its own segment, options added to [rt].
inline std::string lone_slave(const Scratch& s, const std::string& file, int port, const std::string& segment,
                       const std::string& rt_extra = "", const std::string& tail = "") {
    std::string t = sys_test::box_config("slave", "127.0.0.1", port, "127.0.0.1", port + 1, segment, "");
    const std::string rt = "[rt]\npolicy = \"best_effort\"\n";
    t.replace(t.find(rt), rt.size(), rt + rt_extra);
    return s.write(file, t + tail);
}

inline const char* const kGood = "role = \"slave\"\n[devices]\nhand = \"emulated\"\n[link]\npeer = \"127.0.0.1\"\nkey_file = \"link.key\"\n";

// Starts teleopd on `cfg` (at most `duration_s`), its output in DIR/NAME.log.
inline tools::Child start_box(const Scratch& s, const std::string& name, const std::string& cfg, int duration_s = 30) {
    std::string err;
    tools::Child c = tools::spawn(name, {bin("teleopd"), "--config", cfg, "--duration", std::to_string(duration_s)},
                                  s.dir + "/" + name + ".log", &err);
    if (c.pid < 0) fail_msg("%s", err.c_str());
    return c;
}

// Waits (20 s at most) for `c`, started by start_box, to exit by itself; kills it if it does not.
// Returns its output, printed; *exited says whether it exited by itself.
inline std::string output_at_exit(const Scratch& s, const std::string& name, tools::Child& c, bool* exited) {
    *exited = tools::wait_for(c, 20);
    if (!*exited) {
        tools::signal(c, SIGKILL);
        tools::wait_for(c, 5);
    }
    const std::string out = s.read(name + ".log");
    std::printf("%s", out.c_str());
    return out;
}

// The suites' main: the boxes' instance locks in a directory of this run (not /run/teleop, where
// every run's pid-named segments would leave a lock file): the default's logic is the same.
template <std::size_t N>
int run_teleopd_suite(const CMUnitTest (&tests)[N]) {
    char locks[] = "/tmp/teleop-locks-test-XXXXXX";
    const bool own_locks = mkdtemp(locks) != nullptr;
    if (own_locks) setenv("TELEOP_LOCK_DIR", locks, 1);
    const int failed = _cmocka_run_group_tests("tests", tests, N, nullptr, nullptr);
    std::error_code ignored;
    if (own_locks) std::filesystem::remove_all(locks, ignored);
    return failed;
}

}  // namespace sys_test

// A teleopd suite's main(): TELEOPD_SUITE_MAIN(cmocka_unit_test(a), cmocka_unit_test(b), ...).
#define TELEOPD_SUITE_MAIN(...)                                                                           \
    int main() {                                                                                          \
        const struct CMUnitTest tests[] = {__VA_ARGS__};                                                  \
        return sys_test::run_teleopd_suite(tests);                                                        \
    }
