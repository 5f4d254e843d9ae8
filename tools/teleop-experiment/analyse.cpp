#include "tools/teleop-experiment/analyse.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "tools/experiment/psychometric.hpp"
#include "tools/experiment/session_io.hpp"
#include "tools/experiment/staircase.hpp"
#include "tools/experiment/stats.hpp"
#include "tools/teleop-experiment/plots.hpp"
#include "tools/teleop-experiment/runs.hpp"

namespace teleop::experiment_tool {

using namespace experiment;

namespace {

bool exists(const std::string& p) { return std::filesystem::exists(p); }

std::vector<TrialRow> select(const std::vector<TrialRow>& rows, const std::string& experiment, const std::string& phase) {
    std::vector<TrialRow> out;
    for (const TrialRow& r : rows)
        if (r.experiment == experiment && (phase.empty() || r.phase == phase)) out.push_back(r);
    return out;
}

// ---- Exp. 1 ------------------------------------------------------------------------------------
struct Exp1 {
    std::map<std::string, std::map<int, double>> kmrc;  // object -> participant -> K_MRC
    int staircases = 0, converged = 0, violations = 0, trials = 0, participants = 0;
    std::map<int, std::pair<int, int>> per_delta;       // Δk_p -> (n, correct)
    PsychometricFit fit;
    BootstrapCi ci;
    TTest t;
    double kmrc_mean = NAN;
    std::vector<std::string> objects;
};

Exp1 exp1_stats(const std::vector<TrialRow>& all) {
    Exp1 e;
    std::map<std::pair<int, std::string>, std::vector<TrialRow>> runs;
    for (const TrialRow& r : select(all, "exp1", "staircase")) runs[{r.participant, r.object}].push_back(r);
    std::vector<double> every;
    std::set<int> who;
    for (const auto& [key, rs] : runs) who.insert(key.first);
    e.participants = static_cast<int>(who.size());
    for (auto& [key, rs] : runs) {
        std::sort(rs.begin(), rs.end(), [](const TrialRow& a, const TrialRow& b) { return a.trial < b.trial; });
        StaircaseConfig c;
        c.reference_kp = rs.front().reference_kp;
        c.start = rs.front().delta_kp;
        Staircase st(c);
        for (const TrialRow& r : rs) {
            // the staircase's rules, replayed: each trial at the level the rules gave it
            if (st.done() || std::fabs(r.delta_kp - st.delta()) > 1e-6) ++e.violations;
            st.record(r.correct != 0);
            auto& d = e.per_delta[static_cast<int>(std::lround(r.delta_kp))];
            ++d.first;
            d.second += r.correct;
            ++e.trials;
        }
        ++e.staircases;
        if (st.converged()) {
            ++e.converged;
            e.kmrc[key.second][key.first] = st.kmrc();
            every.push_back(st.kmrc());
        }
    }
    e.kmrc_mean = mean(every);
    for (const auto& [o, m] : e.kmrc) e.objects.push_back(o);
    if (e.objects.size() == 2) {
        std::vector<double> a, b;
        for (const auto& [p, k] : e.kmrc[e.objects[0]])
            if (e.kmrc[e.objects[1]].count(p)) { a.push_back(k); b.push_back(e.kmrc[e.objects[1]][p]); }
        e.t = paired_t(a, b);
    }
    std::vector<Block> blocks;
    for (const auto& [d, nk] : e.per_delta) blocks.push_back({d / 400.0, nk.first, nk.second});
    e.fit = fit_psychometric(blocks);
    if (e.fit.converged) e.ci = bootstrap_threshold(blocks, e.fit, 0.91, 400, 17);
    return e;
}

// ---- Exp. 2 ------------------------------------------------------------------------------------
struct Exp2 {
    std::map<std::string, std::pair<int, int>> per_object;                 // object -> (n, correct)
    std::map<std::string, std::map<std::string, int>> confusion;           // shown -> answered -> count
    std::map<int, int> correct_of;                                         // participant -> correct trials
    std::map<int, int> trials_of;
    std::map<std::string, std::vector<double>> time_correct;               // object -> s
    std::map<int, int> training_rounds;                                    // participant -> rounds
    int all_correct = 0, participants = 0, never_trained = 0;
    double min_rate = NAN, max_rate = NAN, mean_rate = NAN;
};

Exp2 exp2_stats(const std::vector<TrialRow>& all, const std::string& mapping) {
    Exp2 e;
    std::map<int, bool> passed;
    for (const TrialRow& r : select(all, "exp2", "")) {
        if (r.mapping != mapping) continue;
        if (r.phase == "training-test") {
            e.training_rounds[r.participant] = std::max(e.training_rounds[r.participant], r.trial);
            passed[r.participant] = passed[r.participant] || r.correct;
            continue;
        }
        if (r.phase != "identification") continue;
        auto& o = e.per_object[r.object];
        ++o.first;
        o.second += r.correct;
        ++e.confusion[r.object][r.answer];
        e.correct_of[r.participant] += r.correct;
        ++e.trials_of[r.participant];
        if (r.correct) e.time_correct[r.object].push_back(r.time_s);
    }
    for (const auto& [p, n] : e.trials_of) {
        ++e.participants;
        e.all_correct += e.correct_of[p] == n;
    }
    for (const auto& [p, ok] : passed) e.never_trained += !ok;
    double lo = INFINITY, hi = -INFINITY, s = 0;
    for (const auto& [obj, nk] : e.per_object) {
        const double r = static_cast<double>(nk.second) / nk.first;
        lo = std::min(lo, r);
        hi = std::max(hi, r);
        s += r;
    }
    if (!e.per_object.empty()) {
        e.min_rate = lo;
        e.max_rate = hi;
        e.mean_rate = s / static_cast<double>(e.per_object.size());
    }
    return e;
}

// A summary key from a name: letters and digits kept, a minus before a digit spelled "m",
// anything else one underscore ("C=-400" -> "C_m400", "alpha=1.5 C=-200 (Eq. 14)" -> ...).
std::string key_name(const std::string& s) {
    std::string k;
    for (std::size_t i = 0; i < s.size(); ++i) {
        const char c = s[i];
        if (std::isalnum(static_cast<unsigned char>(c))) k += c;
        else if (c == '-' && i + 1 < s.size() && std::isdigit(static_cast<unsigned char>(s[i + 1])) && (k.empty() || k.back() == '_')) k += 'm';
        else if (!k.empty() && k.back() != '_') k += '_';
    }
    while (!k.empty() && k.back() == '_') k.pop_back();
    return k;
}

// ---- felt K_m ------------------------------------------------------------------------------------
struct FeltStat { double mean = NAN, sd = NAN; int n = 0; };
using FeltTable = std::map<std::string, std::map<std::string, FeltStat>>;  // mapping -> object -> stat

FeltTable felt_table(const std::string& path, const std::string& condition) {
    std::map<std::string, std::map<std::string, std::vector<double>>> v;
    std::ifstream f(path);
    std::string line;
    while (std::getline(f, line)) {
        std::vector<std::string> c;
        std::stringstream s(line);
        for (std::string x; std::getline(s, x, ',');) c.push_back(x);
        if (c.size() < 12 || c[0] != condition) continue;
        const double k = std::atof(c[8].c_str());
        if (k > 0) v[c[2]][c[1]].push_back(k);
    }
    FeltTable t;
    for (const auto& [m, objs] : v)
        for (const auto& [o, ks] : objs) t[m][o] = {mean(ks), stddev(ks), static_cast<int>(ks.size())};
    return t;
}

}  // namespace

bool analyse(const std::string& dir, Summary* sum, std::string* error) {
    std::vector<TrialRow> rig, large, sweep;
    // the session records (the station's format: simulated and real participants alike)
    if (!read_sessions(dir + "/sessions-rig", &rig, error)) return false;
    if (exists(dir + "/sessions-large") && !read_sessions(dir + "/sessions-large", &large, error)) return false;
    if (exists(dir + "/trials_sweep.csv") && !read_trials(dir + "/trials_sweep.csv", &sweep, error)) return false;
    {
        std::ifstream p(dir + "/params.txt");
        std::string line;
        while (std::getline(p, line)) {
            const auto c = line.find(": ");
            if (c != std::string::npos) sum->add(line.substr(0, c), line.substr(c + 2));
        }
    }
    Plots plots(dir);

    // Exp. 1
    const Exp1 e1 = exp1_stats(rig);
    if (e1.staircases > 0) {
        sum->add("exp1_participants", std::to_string(e1.participants));
        sum->add("exp1_staircases", std::to_string(e1.staircases));
        sum->add("exp1_staircases_converged", std::to_string(e1.converged));
        sum->add("exp1_staircase_rule_violations", std::to_string(e1.violations));
        sum->add("exp1_trials", std::to_string(e1.trials));
        sum->add("exp1_kmrc_mean", e1.kmrc_mean);
        for (const auto& [o, m] : e1.kmrc) {
            std::vector<double> v;
            for (const auto& [p, k] : m) v.push_back(k);
            sum->add("exp1_kmrc_mean_" + key_name(o), mean(v));
        }
        if (e1.t.valid) {
            sum->add("exp1_paired_t", e1.t.t);
            sum->add("exp1_paired_df", e1.t.df, 0);
            sum->add("exp1_paired_p", e1.t.p, 4);
        }
        const auto at = e1.per_delta.find(280);
        if (at != e1.per_delta.end()) {
            sum->add("exp1_detect_at_70pct", static_cast<double>(at->second.second) / at->second.first);
            sum->add("exp1_detect_at_70pct_n", std::to_string(at->second.first));
        }
        sum->add("exp1_fit_converged", std::to_string(e1.fit.converged ? 1 : 0));
        if (e1.fit.converged) {
            sum->add("exp1_fit_m", e1.fit.m, 4);
            sum->add("exp1_fit_w", e1.fit.w, 4);
            sum->add("exp1_fit_p_at_70pct", e1.fit.p(0.70));
            sum->add("exp1_fit_threshold_91pct", e1.fit.threshold(0.91));
            sum->add("exp1_fit_threshold_91pct_ci", std::to_string(e1.ci.lo).substr(0, 5) + " " + std::to_string(e1.ci.hi).substr(0, 5));
        }
        plots.fig8(e1.per_delta, e1.fit, "rig");
        std::ofstream k(dir + "/exp1_kmrc.dat");
        k << "# participant";
        for (const auto& o : e1.objects) k << ' ' << o;
        k << '\n';
        if (!e1.objects.empty())
            for (const auto& [p, v] : e1.kmrc.at(e1.objects.front())) {
                k << p;
                for (const auto& o : e1.objects) k << ' ' << (e1.kmrc.at(o).count(p) ? e1.kmrc.at(o).at(p) : NAN);
                k << '\n';
            }
    }
    const Exp1 l1 = exp1_stats(large);
    if (l1.staircases > 0) {
        sum->add("exp1_large_participants", std::to_string(l1.participants));
        sum->add("exp1_large_staircases_converged", std::to_string(l1.converged) + " of " + std::to_string(l1.staircases));
        sum->add("exp1_large_staircase_rule_violations", std::to_string(l1.violations));
        sum->add("exp1_large_kmrc_mean", l1.kmrc_mean);
        const auto at = l1.per_delta.find(280);
        if (at != l1.per_delta.end()) {
            const Interval w = wilson(at->second.second, at->second.first);
            sum->add("exp1_large_detect_at_70pct", static_cast<double>(at->second.second) / at->second.first);
            sum->add("exp1_large_detect_at_70pct_ci", std::to_string(w.lo).substr(0, 5) + " " + std::to_string(w.hi).substr(0, 5));
        }
        if (l1.t.valid) {
            sum->add("exp1_large_paired_t", l1.t.t);
            sum->add("exp1_large_paired_p", l1.t.p, 4);
        }
        if (l1.fit.converged) {
            sum->add("exp1_large_fit_threshold_91pct", l1.fit.threshold(0.91));
            sum->add("exp1_large_fit_threshold_91pct_ci", std::to_string(l1.ci.lo).substr(0, 5) + " " + std::to_string(l1.ci.hi).substr(0, 5));
        }
        plots.fig8(l1.per_delta, l1.fit, "large");
    }

    // Exp. 2
    for (const char* src : {"rig", "large"}) {
        const std::vector<TrialRow>& rows = std::string(src) == "rig" ? rig : large;
        const std::string pre = std::string(src) == "rig" ? "exp2_" : "exp2_large_";
        std::map<std::string, Exp2> by;
        for (const char* m : {"variable", "constant"}) by[m] = exp2_stats(rows, m);
        if (by["variable"].participants + by["constant"].participants == 0) continue;
        for (const char* m : {"variable", "constant"}) {
            const Exp2& e = by[m];
            const std::string p = pre + m + "_";
            sum->add(p + "participants", std::to_string(e.participants));
            sum->add(p + "min_rate", e.min_rate);
            sum->add(p + "max_rate", e.max_rate);
            sum->add(p + "mean_rate", e.mean_rate);
            sum->add(p + "all_correct", std::to_string(e.all_correct));
            sum->add(p + "never_passed_training", std::to_string(e.never_trained));
            for (const std::string& o : kExp2Objects) {
                const auto it = e.per_object.find(o);
                if (it != e.per_object.end())
                    sum->add(p + "rate_" + key_name(o), static_cast<double>(it->second.second) / it->second.first);
            }
            std::string conf;
            for (const std::string& o : kExp2Objects) {
                conf += conf.empty() ? "" : " | ";
                for (const std::string& a : kExp2Objects)
                    conf += std::to_string(e.confusion.count(o) && e.confusion.at(o).count(a) ? e.confusion.at(o).at(a) : 0) + " ";
            }
            sum->add(p + "confusion_rows_shown_cols_answered", conf);
        }
        // Table 1: identification time of the correct trials, variable against constant, per object
        for (const std::string& o : kExp2Objects) {
            const auto& tv = by["variable"].time_correct[o];
            const auto& tc = by["constant"].time_correct[o];
            const Anova a = one_way_anova({tv, tc});
            const std::string p = pre + "time_" + key_name(o) + "_";
            sum->add(p + "variable_s", mean(tv), 2);
            sum->add(p + "constant_s", mean(tc), 2);
            if (a.valid) {
                sum->add(p + "n", std::to_string(tv.size() + tc.size()));
                sum->add(p + "F", a.f);
                sum->add(p + "p", a.p, 4);
            }
        }
        if (std::string(src) == "rig") {
            plots.fig10(by["variable"].correct_of, by["constant"].correct_of);
            std::map<std::string, std::pair<double, double>> rates;
            for (const std::string& o : kExp2Objects) {
                auto rate = [&](const Exp2& e) {
                    const auto it = e.per_object.find(o);
                    return it == e.per_object.end() ? NAN : static_cast<double>(it->second.second) / it->second.first;
                };
                rates[o] = {rate(by["variable"]), rate(by["constant"])};
            }
            plots.fig11(rates, kExp2Objects, "rig");
        } else {
            std::map<std::string, std::pair<double, double>> rates;
            for (const std::string& o : kExp2Objects) {
                auto rate = [&](const Exp2& e) {
                    const auto it = e.per_object.find(o);
                    return it == e.per_object.end() ? NAN : static_cast<double>(it->second.second) / it->second.first;
                };
                rates[o] = {rate(by["variable"]), rate(by["constant"])};
            }
            plots.fig11(rates, kExp2Objects, "large");
        }
    }

    // felt K_m per object and mapping (the Exp. 2 bank's squeezes)
    if (exists(dir + "/felt.csv")) {
        const FeltTable t = felt_table(dir + "/felt.csv", "exp2");
        for (const char* m : {"variable", "constant"}) {
            if (!t.count(m)) continue;
            double worst = INFINITY;
            for (std::size_t i = 0; i < kExp2Objects.size(); ++i) {
                const auto it = t.at(m).find(kExp2Objects[i]);
                if (it == t.at(m).end()) continue;
                sum->add(std::string("felt_km_") + m + "_" + key_name(kExp2Objects[i]), it->second.mean, 1);
                if (i > 0 && t.at(m).count(kExp2Objects[i - 1]))
                    worst = std::min(worst, it->second.mean / t.at(m).at(kExp2Objects[i - 1]).mean - 1);
            }
            if (std::isfinite(worst)) sum->add(std::string("felt_km_min_neighbour_change_") + m, worst);
        }
        std::map<std::string, std::map<std::string, std::pair<double, double>>> tab;
        for (const auto& [m, objs] : t)
            for (const auto& [o, s] : objs) tab[m][o] = {s.mean, s.sd};
        if (!tab.empty()) plots.felt(tab, kExp2Objects);
        // Exp. 1's objects: the felt ratio at a 70 % change of k_p, what σ was fitted against
        const FeltTable e = felt_table(dir + "/felt.csv", "exp1");
        (void)e;
    }

    // section 5: identification against the mapping's variants
    if (!sweep.empty()) {
        std::map<std::string, std::vector<TrialRow>> by;
        for (const TrialRow& r : sweep) by[r.source].push_back(r);
        std::vector<std::tuple<std::string, double, double, double>> bars;
        std::map<std::string, std::map<double, std::pair<double, double>>> delay;  // mapping -> ms -> rates
        for (const auto& [src, rows] : by) {
            const std::string m = rows.front().mapping;
            const Exp2 e = exp2_stats(rows, m);
            const std::string cond = src.substr(src.find(':') + 1);
            sum->add("sweep_" + key_name(cond) + "_mean_rate", e.mean_rate);
            sum->add("sweep_" + key_name(cond) + "_min_rate", e.min_rate);
            sum->add("sweep_" + key_name(cond) + "_all_correct_fraction",
                     e.participants ? static_cast<double>(e.all_correct) / e.participants : NAN);
            bars.emplace_back(cond, e.mean_rate, e.min_rate,
                              e.participants ? static_cast<double>(e.all_correct) / e.participants : NAN);
            // the delay sweep: its variants, and the Exp. 2 bank (no delay) as its 0 ms
            double ms = -1;
            if (cond.rfind("delay=", 0) == 0) ms = std::atof(cond.c_str() + 6);
            else if (cond == kSweepConstant || cond == kSweepEq14) ms = 0;
            if (ms >= 0) delay[m][ms] = {e.mean_rate, e.min_rate};
        }
        plots.sweep(bars);
        if (delay.size() == 2 && delay.begin()->second.size() > 1) plots.delay(delay);
    }
    if (!plots.ok()) sum->add("plots", "gnuplot failed: " + plots.error());
    else sum->add("plots", plots.written());
    return true;
}

}  // namespace teleop::experiment_tool
