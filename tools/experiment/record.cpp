#include "tools/experiment/record.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace teleop::experiment {

const std::vector<std::string>& model_row_columns() {
    static const std::vector<std::string> c{"experiment", "source", "participant", "mapping", "object", "phase",
                                            "trial", "reference_kp", "delta_kp", "comparison_interval", "answer",
                                            "correct", "grasps", "time_s", "kp_deg_per_m", "ks_paper", "felt_km",
                                            "felt_km_reference", "percept"};
    return c;
}

namespace {
std::string num(double v) {
    char b[64];
    std::snprintf(b, sizeof b, "%.6g", v);
    return b;
}
}  // namespace

std::string csv_row(const TrialRow& r) {
    std::ostringstream o;
    o << r.experiment << ',' << r.source << ',' << r.participant << ',' << r.mapping << ',' << r.object << ','
      << r.phase << ',' << r.trial << ',' << num(r.reference_kp) << ',' << num(r.delta_kp) << ','
      << r.comparison_interval << ',' << r.answer << ',' << r.correct << ',' << r.grasps << ',' << num(r.time_s)
      << ',' << num(r.kp_deg_per_m) << ',' << num(r.ks_paper) << ',' << num(r.felt_km) << ','
      << num(r.felt_km_reference) << ',' << num(r.percept);
    return o.str();
}

bool write_trials(const std::string& path, const std::vector<TrialRow>& rows, std::string* error) {
    std::ofstream f(path);
    if (!f) {
        *error = "cannot write " + path;
        return false;
    }
    for (std::size_t i = 0; i < model_row_columns().size(); ++i) f << (i ? "," : "") << model_row_columns()[i];
    f << '\n';
    for (const TrialRow& r : rows) f << csv_row(r) << '\n';
    return static_cast<bool>(f);
}

namespace {
std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> out;
    std::string cell;
    std::istringstream s(line);
    while (std::getline(s, cell, ',')) out.push_back(cell);
    if (!line.empty() && line.back() == ',') out.emplace_back();
    return out;
}
}  // namespace

bool read_trials(const std::string& path, std::vector<TrialRow>* rows, std::string* error) {
    std::ifstream f(path);
    if (!f) {
        *error = "cannot read " + path;
        return false;
    }
    std::string line;
    if (!std::getline(f, line)) {
        *error = path + ": empty (no header)";
        return false;
    }
    const std::vector<std::string> head = split(line);
    std::map<std::string, std::size_t> at;
    for (std::size_t i = 0; i < head.size(); ++i) at[head[i]] = i;
    for (const std::string& c : model_row_columns())
        if (!at.count(c)) {
            *error = path + ": no column '" + c + "'";
            return false;
        }
    int lineno = 1;
    while (std::getline(f, line)) {
        ++lineno;
        if (line.empty()) continue;
        const std::vector<std::string> v = split(line);
        if (v.size() != head.size()) {
            *error = path + ":" + std::to_string(lineno) + ": " + std::to_string(v.size()) + " cells, header has " +
                     std::to_string(head.size());
            return false;
        }
        auto s = [&](const char* k) { return v[at[k]]; };
        auto d = [&](const char* k) { return std::strtod(v[at[k]].c_str(), nullptr); };
        auto i = [&](const char* k) { return std::atoi(v[at[k]].c_str()); };
        TrialRow r;
        r.experiment = s("experiment"); r.source = s("source"); r.participant = i("participant");
        r.mapping = s("mapping"); r.object = s("object"); r.phase = s("phase"); r.trial = i("trial");
        r.reference_kp = d("reference_kp"); r.delta_kp = d("delta_kp"); r.comparison_interval = i("comparison_interval");
        r.answer = s("answer"); r.correct = i("correct"); r.grasps = i("grasps"); r.time_s = d("time_s");
        r.kp_deg_per_m = d("kp_deg_per_m"); r.ks_paper = d("ks_paper"); r.felt_km = d("felt_km");
        r.felt_km_reference = d("felt_km_reference"); r.percept = d("percept");
        rows->push_back(r);
    }
    return true;
}

void Summary::add(const std::string& key, double v, int decimals) {
    char b[64];
    std::snprintf(b, sizeof b, "%.*f", decimals, v);
    lines_.emplace_back(key, b);
}

void Summary::add(const std::string& key, const std::string& v) { lines_.emplace_back(key, v); }

void Summary::print(std::FILE* out) const {
    for (const auto& [k, v] : lines_) std::fprintf(out, "%s: %s\n", k.c_str(), v.c_str());
}

bool Summary::write(const std::string& path) const {
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (!f) return false;
    print(f);
    return std::fclose(f) == 0;
}

}  // namespace teleop::experiment
