// The candump -l log parser on arbitrary lines, and the replay node on arbitrary log text.
// Properties: a line that parses re-formats (format_line) to a line that parses to the same entry
// (what the writer writes, the parser reads), the interface name is terminated, the DLC is at most
// 8; LogReplay::from_text never crashes on a whole fuzzed log and accounts for every line.
#include <cstdint>
#include <cstring>
#include <string>

#include "drivers/can/can_log.hpp"
#include "drivers/can/emu_bus.hpp"
#include "drivers/can/replay.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace teleop;
using namespace teleop::can;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const char* text = reinterpret_cast<const char*>(data);
    std::size_t begin = 0;
    while (begin <= size) {
        std::size_t end = begin;
        while (end < size && text[end] != '\n') ++end;
        LogEntry e;
        if (parse_line(text + begin, end - begin, e) == ParseStatus::kOk) {
            FUZZ_REQUIRE(e.f.dlc <= 8);
            FUZZ_REQUIRE(std::memchr(e.ifname, '\0', sizeof e.ifname) != nullptr);
            char line[128];
            const std::size_t n = format_line(e.f, e.t, e.ifname, line, sizeof line);
            FUZZ_REQUIRE(n > 0);
            LogEntry back;
            FUZZ_REQUIRE(parse_line(line, n, back) == ParseStatus::kOk);
            FUZZ_REQUIRE(back.f == e.f && back.t == e.t && std::strcmp(back.ifname, e.ifname) == 0);
        }
        begin = end + 1;
    }
    EmuBus bus;
    std::string err;
    auto replay = LogReplay::from_text(bus, std::string(text, size), &err);
    if (replay) {
        replay->start(0);
        bus.advance_to(10 * rt::kMillisecond);
        FUZZ_REQUIRE(replay->sent() <= replay->frames());
    } else {
        FUZZ_REQUIRE(!err.empty());
    }
    return 0;
}
