#include "rt/teleopd/journal.hpp"

#include <cmath>
#include <cstdio>

#include "control/precontact.hpp"
#include "rt/app/telemetry.hpp"
#include "rt/teleopd/box.hpp"

namespace teleop::teleopd {
namespace {

enum Kind { kStarted, kConverged, kAborted, kKp, kOverruns };
constexpr rt::Nanos kLinePeriod = rt::kSecond;
constexpr rt::Nanos kOverrunPeriod = 10 * rt::kSecond;

std::string times(std::uint64_t n) { return n > 1 ? " (" + std::to_string(n) + " times)" : ""; }

std::string deg(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.0f", v);
    return b;
}

}  // namespace

Journal::Journal(const config::TeleopConfig& cfg, const rt::PeriodicRunner& runner)
    : role_(cfg.role), segment_(telemetry_name(cfg)), runner_(runner) {}

bool Journal::due(int kind, rt::Nanos now, rt::Nanos period) {
    ++folded_[kind];
    if (last_line_[kind] != 0 && now - last_line_[kind] < period) return false;
    last_line_[kind] = now;
    return true;
}

void Journal::master_events(rt::Nanos now, std::vector<std::string>* out) {
    if (!master_) {
        auto r = ipc::SegmentReader::open(segment_);
        if (!r) return;
        reader_.emplace(std::move(r).value());
        auto c = reader_->cursor("master", ipc::ChannelCursor::Start::oldest);
        if (!c) return;
        master_.emplace(std::move(c).value());
    }
    app::MasterSample s{};
    while (master_->next(&s) == ipc::ChannelCursor::Poll::sample) {
        using control::PreContactState;
        const auto state = static_cast<PreContactState>(s.precontact);
        if (s.precontact != precontact_) {
            if (state == PreContactState::approach && due(kStarted, now, kLinePeriod))
                out->push_back("pre-contact started" + times(folded_[kStarted])), folded_[kStarted] = 0;
            if (state == PreContactState::kp_set && due(kConverged, now, kLinePeriod))
                out->push_back("pre-contact converged: K_s " + deg(s.ks_paper) + " (confidence " +
                               std::to_string(s.ks_confidence).substr(0, 4) + ")" + times(folded_[kConverged])),
                    folded_[kConverged] = 0;
            if (state == PreContactState::aborted && due(kAborted, now, kLinePeriod))
                out->push_back(std::string("pre-contact aborted: ") +
                               control::to_string(static_cast<control::PreContactAbort>(s.abort)) + times(folded_[kAborted])),
                    folded_[kAborted] = 0;
            precontact_ = s.precontact;
        }
        // k_p ramps between grasps: a change is logged once it has settled (two equal samples)
        const double kp = s.k_p_deg_per_m;
        if (kp == kp_last_ && std::fabs(kp - kp_logged_) >= 0.5) {
            if (kp_logged_ < 0) {
                kp_logged_ = kp;  // the start-up value is no change
            } else if (due(kKp, now, kLinePeriod)) {
                out->push_back("k_p changed: " + deg(kp_logged_) + " -> " + deg(kp) + " deg/m" + times(folded_[kKp]));
                folded_[kKp] = 0;
                kp_logged_ = kp;
            } else {
                --folded_[kKp];  // the same change, still to be logged
            }
        }
        kp_last_ = kp;
    }
}

void Journal::overruns(rt::Nanos now, std::vector<std::string>* out) {
    overruns_seen_.resize(runner_.size(), 0);
    overruns_logged_.resize(runner_.size(), 0);
    for (std::size_t i = 0; i < runner_.size(); ++i) overruns_seen_[i] = runner_.counters(i).overruns.load(std::memory_order_relaxed);
    if (last_line_[kOverruns] != 0 && now - last_line_[kOverruns] < kOverrunPeriod) return;
    bool any = false;
    for (std::size_t i = 0; i < runner_.size(); ++i) {
        const std::uint64_t n = overruns_seen_[i] - overruns_logged_[i];
        if (n == 0) continue;
        any = true;
        out->push_back("loop " + runner_.config(i).name + ": " + std::to_string(n) + " overruns" +
                       (last_line_[kOverruns] ? " in the last " + std::to_string((now - last_line_[kOverruns]) / rt::kSecond) + " s" : "") +
                       " (" + std::to_string(overruns_seen_[i]) + " in total)");
        overruns_logged_[i] = overruns_seen_[i];
    }
    if (any) last_line_[kOverruns] = now;
}

std::vector<std::string> Journal::poll(rt::Nanos now) {
    std::vector<std::string> out;
    if (role_ == config::Role::kMaster) master_events(now, &out);
    overruns(now, &out);
    return out;
}

}  // namespace teleop::teleopd
