// Rate-limited log lines for dropped packets, kept off the hot path: the link thread only counts
// (LinkCounters); a non-real-time thread calls poll() now and then, and gets at most one line per
// drop reason per period naming the reason, how many since the last line, the last source address
// and the running total. The same call returns the link's life events first (EventReporter:
// session up, lost and why, resumed, safe state entered and left), rate-limited alike.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "ipc/link/counters.hpp"
#include "ipc/link/event_log.hpp"
#include "rt/time.hpp"

namespace teleop::link {

class DropReporter {
public:
    explicit DropReporter(rt::Nanos period = rt::kSecond) : period_(period), events_(period) {}
    std::vector<std::string> poll(const LinkCounters& c, rt::Nanos now);

private:
    rt::Nanos period_;
    EventReporter events_;
    std::array<std::uint64_t, kDropReasons> reported_{};
    std::array<rt::Nanos, kDropReasons> last_line_{};
    std::array<bool, kDropReasons> ever_{};
};

}  // namespace teleop::link
