#include "ipc/link/drop_log.hpp"

#include "ipc/link/datagram.hpp"

namespace teleop::link {

std::vector<std::string> DropReporter::poll(const LinkCounters& c, rt::Nanos now) {
    std::vector<std::string> lines = events_.poll(c, now);
    for (std::size_t i = 0; i < kDropReasons; ++i) {
        const std::uint64_t total = c.dropped[i].load(std::memory_order_relaxed);
        if (total == reported_[i]) continue;
        if (ever_[i] && now - last_line_[i] < period_) continue;
        const std::uint64_t src = c.last_source[i].load(std::memory_order_relaxed);
        const PeerAddr from{static_cast<std::uint32_t>(src >> 16), static_cast<std::uint16_t>(src & 0xFFFF)};
        lines.push_back("link: dropped " + std::to_string(total - reported_[i]) + " packet(s): " +
                        to_string(static_cast<DropReason>(i)) + ", last from " + to_string(from) +
                        " (" + std::to_string(total) + " in total)");
        reported_[i] = total;
        last_line_[i] = now;
        ever_[i] = true;
    }
    return lines;
}

}  // namespace teleop::link
