#include "rt/teleopd/chores.hpp"

#include <cstdio>
#include <ctime>

#include "rt/app/telemetry.hpp"

namespace teleop::teleopd {

void Chores::stop(Stop why) noexcept {
    int none = static_cast<int>(Stop::kNone);
    if (stop_.compare_exchange_strong(none, static_cast<int>(why), std::memory_order_acq_rel)) stop_.notify_all();
}

Stop Chores::wait() const noexcept {
    stop_.wait(static_cast<int>(Stop::kNone), std::memory_order_acquire);
    return static_cast<Stop>(stop_.load(std::memory_order_acquire));
}

bool Chores::take_signals() noexcept {
    const timespec zero{0, 0};
    for (;;) {
        const int sig = sigtimedwait(&in_.signals, nullptr, &zero);
        if (sig == SIGUSR1) in_.box->request_precontact();
        else if (sig > 0) { signal_.store(sig, std::memory_order_release); return true; }
        else break;  // EAGAIN: none pending
    }
    if (const int sig = *in_.start_signal; sig != 0) {  // a thread start-up made took it with the handler
        signal_.store(sig, std::memory_order_release);
        return true;
    }
    return false;
}

void Chores::publish_loops(rt::Nanos now) noexcept {
    const rt::PeriodicRunner& r = *in_.runner;
    static const rt::LoopCounters kNoLoop{};  // the record's slots past the box's loops read 0
    auto loop = [&r](std::size_t i) -> const rt::LoopCounters& { return i < r.size() ? r.counters(i) : kNoLoop; };
    app::LoopsSample s{};
    TELEOP_TM_FILL(s, TELEOP_LOOPS_SAMPLE);
    in_.box->loops_channel().write_as(s);
}

void Chores::publish_latency(rt::Nanos now) noexcept {
    const rt::PeriodicRunner& r = *in_.runner;
    for (std::size_t li = 0; li < r.size(); ++li) {
        const rt::LatencyBins& b = r.counters(li).latency_bins;
        for (std::size_t first = 0; first < rt::kLatencyBins; first += app::kLatencySlice) {
            app::LatencySample s{};
            TELEOP_TM_FILL(s, TELEOP_LATENCY_SAMPLE);
            in_.box->latency_channel().write_as(s);
        }
    }
}

// The order of the checks is the order of the reasons' precedence when several hold at once.
void Chores::step(rt::Nanos now) noexcept {
    if (t0_ < 0) t0_ = now;
    Box& box = *in_.box;
    if (take_signals()) return stop(Stop::kSignal);
    for (const std::string& l : drops_.poll(box.link().counters(), now)) std::fprintf(stderr, "teleopd: %s\n", l.c_str());
    if (in_.journal != nullptr)
        for (const std::string& l : in_.journal->poll(now)) std::fprintf(stderr, "teleopd: %s\n", l.c_str());
    if (const std::string l = box.flush_logs(now); !l.empty()) std::fprintf(stderr, "teleopd: %s\n", l.c_str());
    publish_loops(now);
    publish_latency(now);  // after: its counts are at least the ticks publish_loops read
    if (in_.tripped->load(std::memory_order_acquire)) return stop(Stop::kTrip);
    if (box.telemetry_truncated()) return stop(Stop::kTruncated);
    if (box.device_fault()) return stop(Stop::kFault);
    if (box.stop_requested()) return stop(Stop::kCommand);
    if (box.script_done()) return stop(Stop::kScript);
    if (in_.duration > 0 && now - t0_ >= in_.duration) return stop(Stop::kDuration);
}

}  // namespace teleop::teleopd
