// The operator's journal lines beyond the link's (docs/deploy.md, "What the journal shows"): what a
// person at the rig wants to find afterwards in `journalctl -u teleopd-master`, each kind at most
// once a second (overrun bursts once in 10 s), counts folded into the next line:
//   teleopd: pre-contact started            teleopd: pre-contact converged: K_s 412 (confidence 0.93)
//   teleopd: pre-contact aborted: no_contact_timeout
//   teleopd: k_p changed: 400 -> 418 deg/m
//   teleopd: loop hand-io: 12 overruns in the last 10 s (40 in total)
// Read by the chores loop from the box's own telemetry segment (the master channel, every sample
// since the last look) and the loops' counters: nothing on a 1 kHz loop changes for it.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "ipc/telemetry_reader.hpp"
#include "rt/config/config.hpp"
#include "rt/periodic_runner.hpp"

namespace teleop::teleopd {

class Journal {
public:
    Journal(const config::TeleopConfig& cfg, const rt::PeriodicRunner& runner);
    // The lines due now (the chores loop prints them).
    std::vector<std::string> poll(rt::Nanos now);

private:
    void master_events(rt::Nanos now, std::vector<std::string>* out);
    void overruns(rt::Nanos now, std::vector<std::string>* out);
    bool due(int kind, rt::Nanos now, rt::Nanos period);

    config::Role role_;
    std::string segment_;
    const rt::PeriodicRunner& runner_;
    std::optional<ipc::SegmentReader> reader_;
    std::optional<ipc::ChannelCursor> master_;
    std::uint8_t precontact_ = 0;
    double kp_logged_ = -1, kp_last_ = -1;
    std::array<rt::Nanos, 8> last_line_{};
    std::array<std::uint64_t, 8> folded_{};  // events of a kind not yet in a line
    std::vector<std::uint64_t> overruns_seen_;
    std::vector<std::uint64_t> overruns_logged_;
};

}  // namespace teleop::teleopd
