#include "tools/experiment/session_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <dirent.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <sys/stat.h>

namespace teleop::experiment {

std::vector<TrialRecord> to_records(const std::vector<TrialRow>& rows) {
    std::vector<TrialRecord> out;
    std::vector<std::string> mapping_order;
    std::int64_t t = 0;  // the session's clock, ns: the simulated presentations back to back
    for (const TrialRow& r : rows) {
        TrialRecord x;
        x.trial = static_cast<std::uint32_t>(out.size() + 1);
        x.experiment = r.experiment;
        x.phase = r.phase == "staircase" ? "staircase" : r.phase == "identification" ? "identification" : "training-test";
        if (r.experiment == "exp2" && std::find(mapping_order.begin(), mapping_order.end(), r.mapping) == mapping_order.end())
            mapping_order.push_back(r.mapping);
        x.block = r.experiment == "exp2"
                      ? static_cast<std::uint32_t>(std::find(mapping_order.begin(), mapping_order.end(), r.mapping) - mapping_order.begin() + 1)
                      : 1;
        x.mapping = r.mapping;
        x.object = r.object;
        if (r.experiment == "exp1") {
            x.kp_reference_deg_per_m = r.reference_kp;
            x.kp_comparison_deg_per_m = r.reference_kp + r.delta_kp;
            x.answer = r.answer == "1" ? "first" : "second";
        } else {
            x.kp_comparison_deg_per_m = r.kp_deg_per_m;
            x.answer = r.answer;
        }
        x.ks_paper = r.ks_paper > 0 ? r.ks_paper : NAN;
        // the training's test trial is scored (it decides whether training repeats)
        x.correct = r.correct;
        x.response_s = 0.0;  // the model answers when its last grasp ends
        x.t_start_unix_ns = t;
        t += static_cast<std::int64_t>(std::llround(r.time_s * 1e9));
        x.t_end_unix_ns = t;
        x.source = "simulated";
        out.push_back(x);
    }
    return out;
}

TrialRow from_record(const TrialRecord& x, int participant) {
    TrialRow r;
    r.experiment = x.experiment;
    r.source = x.source;
    r.participant = participant;
    r.mapping = x.mapping;
    r.object = x.object;
    r.phase = x.phase == "training" && x.experiment == "exp2" ? "training-test" : x.phase;  // files written before the rename
    r.trial = static_cast<int>(x.trial);
    r.correct = x.correct > 0;
    r.time_s = 1e-9 * static_cast<double>(x.t_end_unix_ns - x.t_start_unix_ns);
    r.ks_paper = std::isfinite(x.ks_paper) ? x.ks_paper : 0.0;
    if (x.experiment == "exp1") {
        r.reference_kp = x.kp_reference_deg_per_m;
        r.delta_kp = x.kp_comparison_deg_per_m - x.kp_reference_deg_per_m;
        r.kp_deg_per_m = x.kp_comparison_deg_per_m;
        const int said = x.answer == "first" ? 1 : 2;
        r.answer = std::to_string(said);
        r.comparison_interval = r.correct ? said : 3 - said;
    } else {
        r.kp_deg_per_m = x.kp_comparison_deg_per_m;
        r.answer = x.answer;
    }
    return r;
}

bool write_sessions(const std::string& root, const std::vector<TrialRow>& rows, unsigned seed, std::string* error) {
    std::map<int, std::vector<TrialRow>> by;
    for (const TrialRow& r : rows) by[r.participant].push_back(r);
    std::error_code ec;
    std::filesystem::remove_all(root, ec);  // a previous run's sessions are not this run's
    mkdir(root.c_str(), 0755);
    for (const auto& [p, rs] : by) {
        char name[32];
        std::snprintf(name, sizeof name, "/p%04d", p);
        const std::string dir = root + name;
        mkdir(dir.c_str(), 0755);
        std::ofstream f(dir + "/" + kTrialsFile);
        f << csv_header();
        for (const TrialRecord& x : to_records(rs)) {
            if (const std::string why = check(x); !why.empty()) {
                *error = dir + ": " + why;
                return false;
            }
            f << csv_row(x);
        }
        std::ofstream s(dir + "/" + kSidecarFile);
        s << "{\"record_version\": " << kRecordVersion << ", \"participant\": " << p << ", \"source\": \"simulated\", \"seed\": "
          << seed << "}\n";
        if (!f || !s) {
            *error = "cannot write " + dir;
            return false;
        }
    }
    return true;
}

bool read_sessions(const std::string& root, std::vector<TrialRow>* rows, std::string* error) {
    DIR* d = opendir(root.c_str());
    if (!d) {
        *error = "no session directory " + root;
        return false;
    }
    std::vector<std::string> dirs;
    while (const dirent* e = readdir(d))
        if (e->d_name[0] != '.') dirs.push_back(e->d_name);
    closedir(d);
    std::sort(dirs.begin(), dirs.end());
    for (std::size_t i = 0; i < dirs.size(); ++i) {
        const std::string dir = root + "/" + dirs[i];
        std::ifstream f(dir + "/" + kTrialsFile);
        if (!f) continue;  // not a session
        int participant = static_cast<int>(i) + 1;
        std::ifstream s(dir + "/" + kSidecarFile);
        std::stringstream side;
        side << s.rdbuf();
        const std::string j = side.str();
        if (const auto at = j.find("\"participant\":"); at != std::string::npos) participant = std::atoi(j.c_str() + at + 14);
        std::string line;
        if (!std::getline(f, line) || line + "\n" != csv_header()) {
            *error = dir + "/" + kTrialsFile + ": not the session record's header (version " + std::to_string(kRecordVersion) + ")";
            return false;
        }
        for (int n = 2; std::getline(f, line); ++n) {
            if (line.empty()) continue;
            TrialRecord x;
            std::string why;
            if (!parse_row(line, x, &why)) {
                *error = dir + "/" + kTrialsFile + ":" + std::to_string(n) + ": " + why;
                return false;
            }
            rows->push_back(from_record(x, participant));
        }
    }
    return true;
}

}  // namespace teleop::experiment
