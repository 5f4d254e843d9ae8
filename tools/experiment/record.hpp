// The per-trial record of both experiments, one CSV row per participant response, and the
// summary's `key: value` lines. One home for the columns (docs/experiments.md lists them); the
// analysis reads rows back by column name, so a file with more columns (a real session's) reads.
#pragma once

#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace teleop::experiment {

struct TrialRow {
    std::string experiment;   // exp1 | exp2
    std::string source;       // rig: presentations on the full stack; bank: sampled from recorded felt K_m
    int participant = 0;
    std::string mapping;      // constant | variable (Exp. 1 is always constant)
    std::string object;       // the object presented (Exp. 1: the staircase's object)
    std::string phase;        // staircase | training | training-test | identification
    int trial = 0;            // within the participant's run of this phase and object/mapping
    double reference_kp = 0;  // °/m (Exp. 1)
    double delta_kp = 0;      // °/m (Exp. 1)
    int comparison_interval = 0;  // 1 or 2 (Exp. 1)
    std::string answer;       // Exp. 1: interval 1|2; Exp. 2: the object named
    int correct = 0;
    int grasps = 0;
    double time_s = 0;        // grasps x time per grasp
    double kp_deg_per_m = 0;  // the k_p the product ran (Exp. 1: the comparison's)
    double ks_paper = 0;      // the pre-contact's K_s (variable mapping)
    double felt_km = 0;       // N/m, mean felt K_m of the presentation (Exp. 1: the comparison)
    double felt_km_reference = 0;  // N/m (Exp. 1)
    double percept = 0;       // the model's decision variable (a real participant leaves it 0)
};

const std::vector<std::string>& model_row_columns();
std::string csv_row(const TrialRow& r);
bool write_trials(const std::string& path, const std::vector<TrialRow>& rows, std::string* error);
bool read_trials(const std::string& path, std::vector<TrialRow>* rows, std::string* error);

// Summary lines: `key: value`, in insertion order.
class Summary {
public:
    void add(const std::string& key, double v, int decimals = 3);
    void add(const std::string& key, const std::string& v);
    void print(std::FILE* out) const;
    bool write(const std::string& path) const;
    const std::vector<std::pair<std::string, std::string>>& lines() const noexcept { return lines_; }

private:
    std::vector<std::pair<std::string, std::string>> lines_;
};

}  // namespace teleop::experiment
