#include "tools/teleop-experiment/runs.hpp"

#include <cstdio>
#include <cstdlib>
#include <random>
#include <sstream>

namespace teleop::experiment_tool {

using experiment::FeltBank;
using experiment::Participant;
using experiment::RunContext;
using experiment::Shown;
using experiment::Stimulus;
using experiment::TrialRow;

const char* const kFeltHeader =
    "condition,object,mapping,kp_set,seed,kp_deg_per_m,ks_paper,squeeze,k_m,f_at_d,k_m_product,duration_s";

unsigned mix_seed(unsigned a, unsigned b, unsigned c, unsigned d) noexcept {
    std::uint64_t h = 0x9E3779B97F4A7C15ull;
    for (std::uint64_t v : {a, b, c, d}) {
        h ^= v + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
        h *= 0xBF58476D1CE4E5B9ull;
        h ^= h >> 31;
    }
    return static_cast<unsigned>(h % 2000000000u) + 1u;
}

std::string record_job(const BankJob& job) {
    SessionRig rig;
    std::ostringstream o;
    double sim = 0, cpu = 0;
    for (const PresentationSpec& spec : job.specs) {
        const PresentationResult r = rig.present(spec);
        sim += r.sim_s;
        cpu += r.cpu_s;
        if (!r.done) {
            std::fprintf(stderr, "teleop-experiment: %s %s %s k_p %.0f seed %u: %s (left out of the bank)\n",
                         job.condition.c_str(), spec.object.c_str(), to_string(spec.mapping), spec.kp_deg_per_m,
                         spec.seed, r.error.c_str());
            o << "#failed 1\n";
            continue;
        }
        for (std::size_t i = 0; i < r.squeezes.size(); ++i) {
            const Squeeze& q = r.squeezes[i];
            char b[400];
            std::snprintf(b, sizeof b, "%s,%s,%s,%.0f,%u,%.2f,%.2f,%zu,%.4f,%.4f,%.4f,%.3f\n", job.condition.c_str(),
                          spec.object.c_str(), job.mapping_label.empty() ? to_string(spec.mapping) : job.mapping_label.c_str(),
                          spec.kp_deg_per_m, spec.seed, r.kp_deg_per_m, r.ks_paper, i + 1, q.valid ? q.k_m : 0.0, q.f_at_d,
                          q.k_m_product, q.duration_s);
            o << b;
        }
    }
    o << "#presentations " << job.specs.size() << "\n#rigs " << rig.rigs_built() << "\n";
    o << "#sim " << sim << " " << cpu << "\n";  // virtual seconds these presentations took (the run's speed figure)
    return o.str();
}

void add_to_banks(const std::string& felt_rows, std::map<std::string, FeltBank>* banks) {
    std::istringstream in(felt_rows);
    std::string line, last;
    experiment::BankRun run;
    std::string key, cond;
    auto flush = [&] {
        if (!key.empty()) (*banks)[cond].add(key, run);
        run = {};
    };
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#' || line.rfind("condition,", 0) == 0) continue;
        std::vector<std::string> v;
        std::stringstream s(line);
        for (std::string c; std::getline(s, c, ',');) v.push_back(c);
        if (v.size() < 12) continue;
        const std::string run_id = v[0] + "|" + v[1] + "|" + v[2] + "|" + v[3] + "|" + v[4];
        if (run_id != last) {
            flush();
            last = run_id;
            cond = v[0];
            key = experiment::bank_key(v[1], v[2], std::atof(v[3].c_str()));
            run.kp_deg_per_m = std::atof(v[5].c_str());
            run.ks_paper = std::atof(v[6].c_str());
        }
        run.k_m.push_back(std::atof(v[8].c_str()));
        run.duration_s.push_back(std::atof(v[11].c_str()));
    }
    flush();
}

namespace {

std::string rows_csv(const std::vector<TrialRow>& rows) {
    std::string out;
    for (const TrialRow& r : rows) out += experiment::csv_row(r) + "\n";
    return out;
}

// A presentation on the full stack for a live participant: the next trial of the participant's
// session rig (each call's seed labels it; the rig's noise is the first's).
experiment::Present live_present(const LiveConfig& c, unsigned stream, int participant, SessionRig* rig, int* counter,
                                 int* failed) {
    return [&c, stream, participant, rig, counter, failed](const Stimulus& s) {
        PresentationSpec p;
        p.object = s.object;
        p.objects_file = c.objects_file;
        p.ks_paper_per_si = c.ks_paper_per_si;
        p.mapping = s.mapping == "variable" ? Mapping::variable : Mapping::constant;
        p.kp_deg_per_m = s.kp;
        p.squeezes = s.grasps;
        p.seed = mix_seed(c.seed, stream, static_cast<unsigned>(participant), static_cast<unsigned>((*counter)++));
        const PresentationResult r = rig->present(p);
        Shown out;
        out.ok = r.done;
        out.kp_deg_per_m = r.kp_deg_per_m;
        out.ks_paper = r.ks_paper;
        if (!r.done) ++*failed;
        if (!r.done)
            std::fprintf(stderr, "teleop-experiment: participant %d %s %s: %s\n", participant, s.object.c_str(),
                         s.mapping.c_str(), r.error.c_str());
        for (const Squeeze& q : r.squeezes) {
            out.felt.k_m.push_back(q.valid ? q.k_m : 0.0);
            out.felt.duration_s.push_back(q.duration_s);
        }
        return out;
    };
}

std::vector<TrialRow> exp1_for(Participant& p, const LiveConfig& c, int participant, const experiment::Present& present,
                               const char* source) {
    std::vector<TrialRow> rows;
    std::mt19937_64 order(mix_seed(c.seed, 11, static_cast<unsigned>(participant)));
    std::vector<std::string> objs = kExp1Objects;
    if (std::bernoulli_distribution(0.5)(order)) std::swap(objs[0], objs[1]);
    for (std::size_t i = 0; i < objs.size(); ++i) {
        const RunContext ctx{participant, source, mix_seed(c.seed, 12, static_cast<unsigned>(participant), static_cast<unsigned>(i))};
        for (TrialRow& r : experiment::run_exp1(p, objs[i], c.staircase, present, ctx)) rows.push_back(r);
    }
    return rows;
}

std::vector<TrialRow> exp2_for(Participant& p, const LiveConfig& c, int participant, const experiment::Present& present,
                               const char* source, const std::vector<std::string>& mappings) {
    std::vector<TrialRow> rows;
    for (std::size_t i = 0; i < mappings.size(); ++i) {
        const RunContext ctx{participant, source, mix_seed(c.seed, 22, static_cast<unsigned>(participant), static_cast<unsigned>(i))};
        for (TrialRow& r : experiment::run_exp2(p, mappings[i], kExp2Objects, c.exp2, present, ctx)) rows.push_back(r);
    }
    return rows;
}

}  // namespace

std::string live_exp1(const LiveConfig& c, int participant) {
    Participant p(c.model, mix_seed(c.seed, 1, static_cast<unsigned>(participant)));
    int counter = 0, failed = 0;
    SessionRig rig;
    const std::string rows = rows_csv(exp1_for(p, c, participant, live_present(c, 1, participant, &rig, &counter, &failed), "rig"));
    return rows + "#failed " + std::to_string(failed) + "\n#presentations " + std::to_string(counter) + "\n#rigs " +
           std::to_string(rig.rigs_built()) + "\n";
}

std::string live_exp2(const LiveConfig& c, int participant) {
    // the same person as in Exp. 1 (same noise stream seed), a new session
    Participant p(c.model, mix_seed(c.seed, 2, static_cast<unsigned>(participant)));
    int counter = 0, failed = 0;
    // each participant ran both mappings; half start with each (the paper does not say which first)
    std::vector<std::string> m{"variable", "constant"};
    if (participant % 2 == 0) std::swap(m[0], m[1]);
    SessionRig rig;
    const std::string rows = rows_csv(exp2_for(p, c, participant, live_present(c, 2, participant, &rig, &counter, &failed), "rig", m));
    return rows + "#failed " + std::to_string(failed) + "\n#presentations " + std::to_string(counter) + "\n#rigs " +
           std::to_string(rig.rigs_built()) + "\n";
}

std::vector<TrialRow> bank_exp1(const FeltBank& bank, const LiveConfig& c, int first, int n) {
    std::vector<TrialRow> rows;
    for (int i = first; i < first + n; ++i) {
        Participant p(c.model, mix_seed(c.seed, 1, static_cast<unsigned>(i)));
        std::mt19937_64 rng(mix_seed(c.seed, 3, static_cast<unsigned>(i)));
        const experiment::Present present = [&](const Stimulus& s) { return bank.draw(s, rng); };
        for (TrialRow& r : exp1_for(p, c, i, present, "bank")) rows.push_back(r);
    }
    return rows;
}

std::vector<TrialRow> bank_exp2(const FeltBank& bank, const LiveConfig& c, int first, int n,
                                const std::vector<std::string>& mappings) {
    std::vector<TrialRow> rows;
    for (int i = first; i < first + n; ++i) {
        Participant p(c.model, mix_seed(c.seed, 2, static_cast<unsigned>(i)));
        std::mt19937_64 rng(mix_seed(c.seed, 4, static_cast<unsigned>(i)));
        const experiment::Present present = [&](const Stimulus& s) { return bank.draw(s, rng); };
        for (TrialRow& r : exp2_for(p, c, i, present, "bank", mappings)) rows.push_back(r);
    }
    return rows;
}

}  // namespace teleop::experiment_tool
