// The analysis of a run directory (or of a real session's files in the same columns): Exp. 1's
// K_MRC, paired t-test, detections per Δk_p and the fitted psychometric function; Exp. 2's rates,
// confusions, participants all correct and the time ANOVA (Table 1); the felt K_m per object and
// mapping; the section 5 sweeps. Writes summary.txt, the tables (*.dat) and the PNG plots.
#pragma once

#include <string>

#include "tools/experiment/record.hpp"

namespace teleop::experiment_tool {

// dir holds sessions-rig/ (required: one session record per participant, the station's format,
// tools/experiment/session_record.hpp), and when present sessions-large/, felt.csv,
// trials_sweep.csv and params.txt (the run's `key: value` lines, e.g. the fitted σ). A real
// study's sessions copied into DIR/sessions-rig/ are analysed the same way. False with *error.
bool analyse(const std::string& dir, experiment::Summary* summary, std::string* error);

}  // namespace teleop::experiment_tool
