#include "tools/teleop-experiment/experiment_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

#include "rt/world/ks_calibration.hpp"
#include "tools/experiment/session_io.hpp"
#include "tools/experiment/stats.hpp"
#include "tools/teleop-experiment/pool.hpp"
#include "tools/teleop-experiment/runs.hpp"

namespace teleop::experiment_tool {

using experiment::FeltBank;
using experiment::TrialRow;

namespace {

constexpr double kReferenceKp = 400.0;  // §4.1.2
constexpr double kMaxDelta = 560.0;     // the staircase's ceiling (140 %) and the bank's last level

struct Variant {
    const char* name;
    double alpha, c, bias, delay_s;
    Mapping mapping = Mapping::variable;
};
// Section 5: α with C keeping K_s = 400 at k_p = 400; C at α = 1.5; the estimator biased; the link
// under both mappings. α = 0 (the constant mapping) and α = 1.5, C = −200 (Eq. 14) are the Exp. 2
// bank itself, which is also the delay sweep's 0 ms.
constexpr Variant kVariants[] = {
    {"alpha=0.75", 0.75, 100, 1, 0},     {"alpha=3", 3, -800, 1, 0},        {"C=-400", 1.5, -400, 1, 0},
    {"C=0", 1.5, 0, 1, 0},               {"ks-bias=0.8", 1.5, -200, 0.8, 0}, {"ks-bias=1.2", 1.5, -200, 1.2, 0},
    {"delay=10ms", 1.5, -200, 1, 0.010}, {"delay=25ms", 1.5, -200, 1, 0.025}, {"delay=50ms", 1.5, -200, 1, 0.050},
    {"delay=10ms constant", 0, 0, 1, 0.010, Mapping::constant}, {"delay=25ms constant", 0, 0, 1, 0.025, Mapping::constant},
    {"delay=50ms constant", 0, 0, 1, 0.050, Mapping::constant}};

PresentationSpec spec_of(const RunOptions& o, const std::string& object, Mapping m, double kp, int squeezes, unsigned seed) {
    PresentationSpec s;
    s.object = object;
    s.objects_file = o.objects_file;
    s.mapping = m;
    s.kp_deg_per_m = kp;
    s.squeezes = squeezes;
    s.seed = seed;
    s.ks_paper_per_si = o.ks_paper_per_si;
    return s;
}

// One rig per job (SessionRig): Exp. 1's levels on one object in a row; Exp. 2's four objects
// under one mapping; each section 5 variant's four objects (its α, C, bias or delay is the rig's).
std::vector<BankJob> bank_jobs(const RunOptions& o, const experiment::ParticipantConfig& model) {
    std::vector<BankJob> jobs;
    unsigned n = 0;
    // every staircase level when the large N samples them; else only what σ is fitted on
    std::vector<double> levels;
    for (double d = 0; d <= kMaxDelta; d += 40)
        if (o.large > 0 || d == 0 || d == 280) levels.push_back(d);
    for (const std::string& obj : kExp1Objects)
        for (int s = 0; s < o.bank_seeds; ++s) {
            BankJob job{"exp1", {}, ""};
            for (double d : levels)
                job.specs.push_back(spec_of(o, obj, Mapping::constant, kReferenceKp + d, 4, mix_seed(o.seed, 100, ++n)));
            jobs.push_back(job);
        }
    if (o.command == "exp1") return jobs;
    for (Mapping m : {Mapping::constant, Mapping::variable})
        for (int s = 0; s < (o.large > 0 ? 3 : 1) * o.bank_seeds; ++s) {
            BankJob job{"exp2", {}, ""};
            for (const std::string& obj : kExp2Objects)
                job.specs.push_back(spec_of(o, obj, m, kReferenceKp, model.max_grasps, mix_seed(o.seed, 200, ++n)));
            jobs.push_back(job);
        }
    if (!o.sweeps) return jobs;
    for (const Variant& v : kVariants) {
        if (v.delay_s > 0 && !o.delay_sweep) continue;
        for (int s = 0; s < o.bank_seeds; ++s) {
            BankJob job{v.name, {}, ""};
            for (const std::string& obj : kExp2Objects) {
                PresentationSpec p = spec_of(o, obj, v.mapping, kReferenceKp, 6, mix_seed(o.seed, 300, ++n));
                p.alpha = v.alpha;
                p.c = v.c;
                p.ks_bias = v.bias;
                p.link_delay_s = v.delay_s;
                job.specs.push_back(p);
            }
            jobs.push_back(job);
        }
    }
    return jobs;
}

// The equal-ratio mapping (section 5): per object a constant k_p from the calibration (the median
// K_s each object's pre-contacts estimated in the Exp. 2 bank) such that k_f·k_p·K_s steps by the
// same ratio R between neighbours, R chosen so the softest-to-hardest range equals Eq. (14)'s.
// An idealisation: a lab would map each placement's own estimate through the same table.
std::vector<BankJob> equal_ratio_jobs(const RunOptions& o, const FeltBank& exp2, std::string* note) {
    std::vector<double> ks;
    for (const std::string& obj : kExp2Objects) {
        std::vector<double> v;
        if (const auto* rs = exp2.runs(experiment::bank_key(obj, "variable", 0)))
            for (const auto& r : *rs) v.push_back(r.ks_paper);
        if (v.empty()) return {};
        std::sort(v.begin(), v.end());
        ks.push_back(v[v.size() / 2]);
    }
    auto eq14 = [](double k) { return std::clamp(1.5 * (k - 400) + 400, 100.0, 1200.0); };
    const double range = eq14(ks[3]) * ks[3] / (eq14(ks[0]) * ks[0]);
    const double r = std::cbrt(range);
    const double g = std::pow(ks[0] * ks[1] * ks[2] * ks[3], 0.25);
    std::vector<BankJob> jobs(static_cast<std::size_t>(o.bank_seeds), BankJob{"equal-ratio", {}, "equal-ratio"});
    unsigned n = 0;
    char buf[256];
    std::string desc;
    for (std::size_t i = 0; i < ks.size(); ++i) {
        const double kp = std::clamp(kReferenceKp * (g / ks[i]) * std::pow(r, static_cast<double>(i) - 1.5), 100.0, 1200.0);
        std::snprintf(buf, sizeof buf, "%s%s K_s %.0f -> k_p %.0f", desc.empty() ? "" : ", ", kExp2Objects[i].c_str(), ks[i], kp);
        desc += buf;
        for (BankJob& job : jobs)
            job.specs.push_back(spec_of(o, kExp2Objects[i], Mapping::constant, kp, 6, mix_seed(o.seed, 400, ++n)));
    }
    std::snprintf(buf, sizeof buf, "R %.2f per neighbour: ", r);
    *note = buf + desc;
    return jobs;
}

// The sum of a job tag's numbers ("#failed N", "#presentations N") over the jobs' texts.
long tagged(const std::vector<std::string>& outs, const char* tag) {
    long n = 0;
    const std::string t = std::string("#") + tag + " ";
    for (const std::string& o : outs) {
        std::istringstream in(o);
        for (std::string line; std::getline(in, line);)
            if (line.rfind(t, 0) == 0) n += std::atol(line.c_str() + t.size());
    }
    return n;
}

// A job's text without its "#sim" line (the felt CSV holds only rows).
std::string rows_only(const std::string& t) {
    std::string out;
    std::istringstream in(t);
    for (std::string line; std::getline(in, line);)
        if (!line.empty() && line[0] != '#') out += line + "\n";
    return out;
}

bool write_text(const std::string& path, const std::string& text) {
    std::ofstream f(path);
    f << text;
    return static_cast<bool>(f);
}

// The presentations' virtual and CPU seconds (the "#sim S CPU" line each job ends with).
std::pair<double, double> sim_seconds(const std::vector<std::string>& outs) {
    double s = 0, c = 0;
    for (const std::string& t : outs) {
        std::istringstream in(t);
        for (std::string line; std::getline(in, line);) {
            double a = 0, b = 0;
            if (std::sscanf(line.c_str(), "#sim %lf %lf", &a, &b) == 2) { s += a; c += b; }
        }
    }
    return {s, c};
}

}  // namespace

bool run_experiments(const RunOptions& opts, std::string* error) {
    RunOptions o = opts;
    std::ostringstream params;
    // 0. the K_s scale as a lab gets it (issue 11 §2): a pre-contact on each Exp. 2 object, the
    // median estimate mapped to 400 (world::run_calibration, what `teleop-demo --calibrate` does)
    {
        config::TeleopConfig sc;
        sc.emulation.objects_file = o.objects_file;
        sc.emulation.seed = o.seed;
        world::Calibration cal;
        if (!world::run_calibration(sc, {kExp2Objects.begin(), kExp2Objects.end()}, "this run", &cal, error)) return false;
        o.ks_paper_per_si = cal.ks_paper_per_si;
        params << "ks_paper_per_si: " << cal.ks_paper_per_si << " (" << cal.note << ")\n";
    }
    LiveConfig live;
    live.objects_file = o.objects_file;
    live.seed = o.seed;
    live.ks_paper_per_si = o.ks_paper_per_si;
    live.staircase.reference_kp = kReferenceKp;
    live.staircase.max = kMaxDelta;
    live.staircase.start = o.staircase_start;
    const std::string scratch = o.out + "/.jobs";
    mkdir(scratch.c_str(), 0755);

    // 1. banks
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<BankJob> jobs = bank_jobs(o, live.model);
    std::vector<std::string> outs = run_parallel(static_cast<int>(jobs.size()), o.jobs,
                                                 [&](int j) { return record_job(jobs[static_cast<std::size_t>(j)]); }, scratch, error);
    if (outs.empty() && !jobs.empty()) return false;
    std::map<std::string, FeltBank> banks;
    std::string felt = std::string(kFeltHeader) + "\n";
    for (const std::string& t : outs) {
        add_to_banks(t, &banks);
        felt += rows_only(t);
    }
    const double bank_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto [bank_sim, bank_cpu] = sim_seconds(outs);
    const long bank_failed = tagged(outs, "failed");
    params << "bank_presentations: " << tagged(outs, "presentations") << "\nbank_rigs: " << tagged(outs, "rigs")
           << "\nbank_sim_s: " << bank_sim << "\nbank_cpu_s: " << bank_cpu
           << "\nbank_wall_s: " << bank_wall << " (" << o.jobs << " workers)\nrig_sim_s_per_cpu_s: " << bank_sim / bank_cpu
           << "\nrig_sim_s_per_wall_s: " << bank_sim / bank_wall << "\nbank_presentations_failed: " << bank_failed << "\n";

    // 2. σ on Exp. 1 only
    std::vector<std::pair<std::vector<double>, std::vector<double>>> pairs;
    for (const std::string& obj : kExp1Objects) {
        const auto ref = banks["exp1"].pooled_km(experiment::bank_key(obj, "constant", kReferenceKp));
        const auto cmp = banks["exp1"].pooled_km(experiment::bank_key(obj, "constant", kReferenceKp + 280));
        pairs.emplace_back(ref, cmp);
        if (!ref.empty() && !cmp.empty())
            params << "felt_ratio_at_70pct_" << (obj == "ocean-ball" ? "ocean_ball" : "water_bottle") << ": "
                   << experiment::mean(cmp) / experiment::mean(ref) << "\n";
    }
    live.model.sigma = o.sigma >= 0 ? o.sigma : experiment::fit_sigma(pairs, 0.91, live.model.grasps_2afc);
    if (!std::isfinite(live.model.sigma)) {
        *error = "the Exp. 1 bank has no felt K_m at k_p 400 or 680: cannot fit sigma";
        return false;
    }
    params << "model_sigma: " << live.model.sigma << (o.sigma >= 0 ? " (given)" : " (fitted: 91 % at a 70 % change, Exp. 1 bank)")
           << "\nmodel_grasps_per_interval: " << live.model.grasps_2afc << "\nmodel_max_grasps: " << live.model.max_grasps
           << "\nmodel_decide_at: " << live.model.decide_at << "\nmodel_untrained_ratio: " << live.model.untrained_ratio
           << "\nmodel_memory_sigma: " << live.model.memory_sigma << "\n";

    // 3. live participants (and the equal-ratio bank, which needs the Exp. 2 calibration)
    std::string note;
    const std::vector<BankJob> er = o.command == "all" && o.sweeps ? equal_ratio_jobs(o, banks["exp2"], &note) : std::vector<BankJob>{};
    if (!note.empty()) params << "equal_ratio_mapping: " << note << "\n";
    const bool e1 = o.command != "exp2", e2 = o.command != "exp1";
    const int n1 = e1 ? o.participants : 0, n2 = e2 ? o.participants : 0;
    const auto t1 = std::chrono::steady_clock::now();
    // the longest jobs first, so the two workers end together
    const int total = n1 + n2 + static_cast<int>(er.size());
    outs = run_parallel(total, o.jobs, [&](int j) -> std::string {
        if (j < n2) return live_exp2(live, j + 1);
        if (j < n2 + n1) return live_exp1(live, j - n2 + 1);
        return record_job(er[static_cast<std::size_t>(j - n1 - n2)]);
    }, scratch, error);
    if (outs.empty() && total > 0) return false;
    std::string trials;
    for (const std::string& c : experiment::model_row_columns()) trials += (trials.empty() ? "" : ",") + c;
    trials += "\n";
    for (int j = 0; j < n1 + n2; ++j) trials += rows_only(outs[static_cast<std::size_t>(j)]);
    const std::vector<std::string> live_outs(outs.begin(), outs.begin() + n1 + n2);
    params << "live_presentations: " << tagged(live_outs, "presentations") << "\nlive_rigs: " << tagged(live_outs, "rigs")
           << "\nlive_presentations_failed: "
           << tagged(live_outs, "failed") << "\n";
    for (int j = n1 + n2; j < total; ++j) {
        add_to_banks(outs[static_cast<std::size_t>(j)], &banks);
        felt += rows_only(outs[static_cast<std::size_t>(j)]);
    }
    params << "live_participants: " << o.participants << "\nlive_wall_s: "
           << std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count() << "\n";

    // 4. the large N, sampled on the banks
    std::vector<TrialRow> large, sweep;
    if (o.large > 0) {
        if (e1) for (TrialRow& r : bank_exp1(banks["exp1"], live, 1001, o.large)) large.push_back(r);
        if (e2) for (TrialRow& r : bank_exp2(banks["exp2"], live, 1001, o.large, {"variable", "constant"})) large.push_back(r);
        params << "large_participants: " << o.large << " (perception sampled on per-squeeze felt K_m recorded from full-stack runs)\n";
    }
    if (o.command == "all" && o.sweeps && o.large > 0) {
        auto add = [&](const std::string& cond, const FeltBank& b, const char* mapping) {
            for (TrialRow& r : bank_exp2(b, live, 2001, o.large, {mapping})) {
                r.source = "sweep:" + cond;
                sweep.push_back(r);
            }
        };
        add(kSweepConstant, banks["exp2"], "constant");
        add(kSweepEq14, banks["exp2"], "variable");
        for (const Variant& v : kVariants)
            if (banks.count(v.name)) add(v.name, banks[v.name], to_string(v.mapping));
        if (banks.count("equal-ratio")) add("equal-ratio", banks["equal-ratio"], "equal-ratio");
    }
    params << "seed: " << o.seed << "\n";
    // the per-trial record: the station's session format (what the analysis reads), and the
    // model's own rows beside it (grasps, felt K_m, percepts)
    std::vector<TrialRow> rig;
    if (!write_text(o.out + "/trials_model.csv", trials) || !experiment::read_trials(o.out + "/trials_model.csv", &rig, error) ||
        !experiment::write_sessions(o.out + "/sessions-rig", rig, o.seed, error) ||
        !experiment::write_sessions(o.out + "/sessions-large", large, o.seed, error)) {
        if (error->empty()) *error = "cannot write the results in " + o.out;
        return false;
    }
    if (!write_text(o.out + "/felt.csv", felt) ||
        !experiment::write_trials(o.out + "/trials_model_large.csv", large, error) ||
        !experiment::write_trials(o.out + "/trials_sweep.csv", sweep, error) || !write_text(o.out + "/params.txt", params.str())) {
        if (error->empty()) *error = "cannot write the results in " + o.out;
        return false;
    }
    rmdir(scratch.c_str());
    return true;
}

}  // namespace teleop::experiment_tool
