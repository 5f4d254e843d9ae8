#include "drivers/hand_emu/bus_budget.hpp"

#include <algorithm>
#include <vector>

#include "drivers/barrett/puck.hpp"

namespace teleop::hand_emu {

namespace {

using barrett::IdFields;

bool host_request(const IdFields& id, const can::Frame& f) {
    return id.from == barrett::kHostId && id.group && f.dlc == 1;
}
// A streamed set-point: the host's 32-bit SET (DLC 6) to one of the hand's pucks.
int setpoint_digit(const IdFields& id, const can::Frame& f) {
    if (id.from != barrett::kHostId || id.group || f.dlc != 6 || (f.data[0] & barrett::kSetBit) == 0) return -1;
    const int d = id.to - barrett::kFirstHandId;
    return d >= 0 && d < 4 ? d : -1;
}
int puck_digit(const IdFields& id) {
    const int d = id.from - barrett::kFirstHandId;
    return d >= 0 && d < 4 ? d : -1;
}

struct Reply {
    rt::Nanos end, requested;
};

// now - the request time of the newest reply that had arrived by `now`; none yet: now - `since`
// (the log's first tick). `next` is a cursor into `replies`: `now` only grows.
rt::Nanos age_at(const std::vector<Reply>& replies, std::size_t& next, rt::Nanos now, rt::Nanos since) {
    while (next < replies.size() && replies[next].end <= now) ++next;
    return now - (next == 0 ? since : replies[next - 1].requested);
}

}  // namespace

BusBudget measure_bus_budget(const can::WireLog& log, rt::Nanos period, int skip) {
    BusBudget b;
    b.worst_window = log.worst_window(rt::kMillisecond);
    b.worst_window_pct = 100.0 * static_cast<double>(b.worst_window) / static_cast<double>(rt::kMillisecond);

    std::vector<rt::Nanos> ticks;  // each tick's request time
    std::vector<Reply> position[4], strain[4];
    rt::Nanos last_request = -1;  // the newest host request on the wire before the frame at hand
    for (std::size_t i = 0; i < log.size(); ++i) {
        const can::WireRecord& r = log[i];
        const IdFields id = barrett::split_id(r.f.id);
        if (host_request(id, r.f)) {
            ticks.push_back(r.ready_at);
            last_request = r.ready_at;
            continue;
        }
        const int d = puck_digit(id);
        if (d < 0 || !id.group || last_request < 0) continue;
        if (id.to == barrett::kGroupPosition) position[d].push_back(Reply{r.end, last_request});
        if (id.to == barrett::kGroupReply && d < 3) strain[d].push_back(Reply{r.end, last_request});
    }
    if (ticks.size() < 2) return b;
    b.ticks = static_cast<int>(ticks.size()) - 1;

    // Each frame to the tick it was queued in.
    std::vector<rt::Nanos> tick_end(ticks.size(), 0);
    std::vector<bool> position_tick(ticks.size(), false);
    b.setpoint_sent_min = period;
    for (std::size_t i = 0; i < log.size(); ++i) {
        const can::WireRecord& r = log[i];
        const auto it = std::upper_bound(ticks.begin(), ticks.end(), r.ready_at);
        if (it == ticks.begin()) continue;
        const std::size_t k = static_cast<std::size_t>(it - ticks.begin()) - 1;
        if (k + 1 >= ticks.size()) continue;  // the last tick may be cut off
        const IdFields id = barrett::split_id(r.f.id);
        tick_end[k] = std::max(tick_end[k], r.end - ticks[k]);
        if (puck_digit(id) >= 0 && id.group && id.to == barrett::kGroupPosition) position_tick[k] = true;
        if (const int d = setpoint_digit(id, r.f); d >= 0) {
            ++b.setpoints[d];
            b.setpoint_wait_max = std::max(b.setpoint_wait_max, r.start - r.ready_at);
            b.setpoint_sent_min = std::min(b.setpoint_sent_min, r.ready_at - ticks[k]);
            b.setpoint_sent_max = std::max(b.setpoint_sent_max, r.ready_at - ticks[k]);
        }
    }
    std::size_t pos_next[4] = {}, sg_next[3] = {};
    for (std::size_t k = 0; k + 1 < ticks.size(); ++k) {
        rt::Nanos& end = position_tick[k] ? b.position_tick_end : b.strain_tick_end;
        end = std::max(end, tick_end[k]);
        if (tick_end[k] > period) ++b.ticks_over_period;
        if (static_cast<int>(k) < skip) continue;
        for (int d = 0; d < 4; ++d) {
            b.position_age_max = std::max(b.position_age_max, age_at(position[d], pos_next[d], ticks[k], ticks[0]));
            if (d < 3) b.strain_age_max = std::max(b.strain_age_max, age_at(strain[d], sg_next[d], ticks[k], ticks[0]));
        }
    }
    const double seconds = static_cast<double>(b.ticks) * static_cast<double>(period) / static_cast<double>(rt::kSecond);
    b.setpoint_hz_min = static_cast<double>(*std::min_element(b.setpoints, b.setpoints + 4)) / seconds;
    return b;
}

}  // namespace teleop::hand_emu
