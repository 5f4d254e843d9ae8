#include "drivers/can/wire_log.hpp"

#include <algorithm>

namespace teleop::can {

rt::Nanos WireLog::busy_in(rt::Nanos a, rt::Nanos b) const noexcept {
    // the first frame that ends after a; frames do not overlap, so ends are in order too
    auto it = std::upper_bound(records_.begin(), records_.end(), a,
                               [](rt::Nanos t, const WireRecord& r) { return t < r.end; });
    rt::Nanos busy = 0;
    for (; it != records_.end() && it->start < b; ++it) busy += std::min(it->end, b) - std::max(it->start, a);
    return busy;
}

rt::Nanos WireLog::worst_window(rt::Nanos width) const noexcept {
    // The wire time in [x, x + width) is piecewise linear in x and changes slope only where x or
    // x + width crosses a frame's edge, so its maximum is at x = some start or x + width = some end.
    rt::Nanos worst = 0;
    for (const WireRecord& r : records_) {
        worst = std::max(worst, busy_in(r.start, r.start + width));
        worst = std::max(worst, busy_in(r.end - width, r.end));
    }
    return worst;
}

}  // namespace teleop::can
