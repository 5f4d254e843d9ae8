// The session recorder: one directory per session, SESSION_DIR/trials.csv (the trial record of
// tools/experiment/session_record.hpp, appended and fsync'd per trial) and SESSION_DIR/session.json
// (the sidecar, replaced atomically after every event). A session whose directory already exists
// is resumed: its rows are read back (a torn last line, the trial a crash interrupted, is cut off
// and named in the sidecar) and numbering goes on.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tools/experiment/session_record.hpp"

namespace teleop::station {

struct SessionContext {  // what the station knows of the rig, written into every sidecar
    std::string config_hash;  // SHA-256 of the box configs named on the command line
    std::string git_revision;
    nlohmann::json boxes;     // {"master": SEGMENT, "slave": SEGMENT}
};

class Session {
public:
    // Starts (or resumes) the session described by {"participant", "experiment", "seed",
    // "mapping_order"?, "object"?, "manual"?}; false and *why on bad input or a file error.
    static std::optional<Session> start(const std::string& root, const nlohmann::json& params, const SessionContext& ctx,
                                        std::string* why);

    // Appends one finished trial (its number and source are the session's); the record as written.
    bool add_trial(const nlohmann::json& row, nlohmann::json* written, std::string* why);
    bool add_record(experiment::TrialRecord r, nlohmann::json* written, std::string* why);
    void log_event(nlohmann::json event);  // a command, its acknowledgement, a note
    bool end(std::string* why);

    const std::string& dir() const { return dir_; }
    nlohmann::json summary() const;
    // A resumed session's trials as read back (the procedure replays their answers).
    const std::vector<experiment::TrialRecord>& recovered() const { return recovered_; }

private:
    bool save_sidecar(std::string* why);
    std::string dir_;
    nlohmann::json sidecar_;
    std::uint32_t trials_ = 0;
    std::vector<experiment::TrialRecord> recovered_;
};

// Unix time in ns, now.
std::int64_t unix_ns();

}  // namespace teleop::station
