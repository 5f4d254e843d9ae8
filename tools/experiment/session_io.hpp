// The simulated participants' trials in the station's session record (session_record.hpp, the one
// home of its layout): one directory per participant session, trials.csv and a session.json
// sidecar, so the analysis reads simulated and real sessions alike. The record has no participant
// column (a session is one participant) and no model internals; TrialRow keeps those (the model's
// own CSV, record.hpp).
#pragma once

#include <string>
#include <vector>

#include "tools/experiment/record.hpp"
#include "tools/experiment/session_record.hpp"

namespace teleop::experiment {

// A participant's rows (any order of experiments; trial numbers are given in row order) as a
// session record. block: the position of the row's mapping in that participant's Exp. 2 order.
std::vector<TrialRecord> to_records(const std::vector<TrialRow>& rows);
// Back to rows for the analysis: participant given, delta and the comparison's interval derived
// (from the two k_p and from answer + correct), time from t_end - t_start.
TrialRow from_record(const TrialRecord& r, int participant);

// ROOT/p<NNNN>/trials.csv and session.json, one per participant of `rows`.
bool write_sessions(const std::string& root, const std::vector<TrialRow>& rows, unsigned seed, std::string* error);
// Every ROOT/*/trials.csv (sorted by directory name); the participant from the sidecar's
// "participant" when present, else the directory's position.
bool read_sessions(const std::string& root, std::vector<TrialRow>* rows, std::string* error);

}  // namespace teleop::experiment
