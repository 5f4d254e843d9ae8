#include "tools/experiment/protocols.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::experiment {

namespace {
double mean_km(const Felt& f) {
    double s = 0;
    int n = 0;
    for (double k : f.k_m)
        if (k > 0) { s += k; ++n; }
    return n ? s / n : 0.0;
}
}  // namespace

std::vector<TrialRow> run_exp1(Participant& p, const std::string& object, const StaircaseConfig& sc,
                               const Present& present, const RunContext& ctx) {
    std::vector<TrialRow> rows;
    std::mt19937_64 rng(ctx.seed);
    Staircase st(sc);
    const int grasps = p.config().grasps_2afc;
    while (!st.done()) {
        const double delta = st.delta();
        const Shown ref = present({object, "constant", sc.reference_kp, grasps});
        const Shown cmp = present({object, "constant", sc.reference_kp + delta, grasps});
        // the two stimuli in random order (§4.1.2)
        const int cmp_interval = std::bernoulli_distribution(0.5)(rng) ? 1 : 2;
        const Decision d = cmp_interval == 1 ? p.choose_stiffer(cmp.felt, ref.felt) : p.choose_stiffer(ref.felt, cmp.felt);
        TrialRow r;
        r.experiment = "exp1";
        r.source = ctx.source;
        r.participant = ctx.participant;
        r.mapping = "constant";
        r.object = object;
        r.phase = "staircase";
        r.trial = st.trials() + 1;
        r.reference_kp = sc.reference_kp;
        r.delta_kp = delta;
        r.comparison_interval = cmp_interval;
        r.answer = std::to_string(d.answer);
        r.correct = d.answer == cmp_interval;
        r.grasps = d.grasps;
        r.time_s = d.time_s;
        r.kp_deg_per_m = cmp.kp_deg_per_m;
        r.felt_km = mean_km(cmp.felt);
        r.felt_km_reference = mean_km(ref.felt);
        r.percept = cmp_interval == 2 ? d.percept : -d.percept;  // comparison minus reference
        rows.push_back(r);
        st.record(r.correct != 0);
    }
    return rows;
}

std::vector<int> identification_order(int trials, std::mt19937_64& rng) {
    std::vector<int> order;
    for (int i = 0; i < trials; ++i) order.push_back(i % kObjects);
    // the fifth (and any further) trial: a random object, not a fixed one
    for (int i = kObjects; i < trials; ++i) order[static_cast<std::size_t>(i)] = std::uniform_int_distribution<int>(0, kObjects - 1)(rng);
    std::shuffle(order.begin(), order.end(), rng);
    return order;
}

std::vector<TrialRow> run_exp2(Participant& p, const std::string& mapping, const ObjectSet& objects,
                               const Exp2Config& cfg, const Present& present, const RunContext& ctx) {
    std::vector<TrialRow> rows;
    std::mt19937_64 rng(ctx.seed);
    const int max_grasps = p.config().max_grasps;
    auto row = [&](const char* phase, int trial, int object, const Shown& s, const Decision& d) {
        TrialRow r;
        r.experiment = "exp2";
        r.source = ctx.source;
        r.participant = ctx.participant;
        r.mapping = mapping;
        r.object = objects[static_cast<std::size_t>(object)];
        r.phase = phase;
        r.trial = trial;
        r.answer = d.answer >= 0 ? objects[static_cast<std::size_t>(d.answer)] : "";
        r.correct = d.answer == object;
        r.grasps = d.grasps;
        r.time_s = d.time_s;
        r.kp_deg_per_m = s.kp_deg_per_m;
        r.ks_paper = s.ks_paper;
        r.felt_km = mean_km(s.felt);
        r.percept = d.percept;
        rows.push_back(r);
    };
    p.forget();
    bool passed = false;
    for (int round = 1; round <= cfg.max_training_rounds && !passed; ++round) {
        // five labelled grasps of one training object, then of the other (§4.2.1)
        std::array<int, 2> pair = kTraining;
        if (std::bernoulli_distribution(0.5)(rng)) std::swap(pair[0], pair[1]);
        for (int o : pair) p.train(o, present({objects[static_cast<std::size_t>(o)], mapping, 400.0, cfg.training_grasps}).felt);
        // the test trial: the pictures removed, one of the two
        const int o = kTraining[std::bernoulli_distribution(0.5)(rng) ? 1 : 0];
        const Shown s = present({objects[static_cast<std::size_t>(o)], mapping, 400.0, max_grasps});
        const Decision d = p.identify(s.felt, {kTraining[0], kTraining[1]});
        row("training-test", round, o, s, d);
        passed = d.answer == o;
    }
    const std::vector<int> order = identification_order(cfg.identification_trials, rng);
    for (std::size_t t = 0; t < order.size(); ++t) {
        const int o = order[t];
        const Shown s = present({objects[static_cast<std::size_t>(o)], mapping, 400.0, max_grasps});
        const Decision d = p.identify(s.felt, {0, 1, 2, 3});
        row("identification", static_cast<int>(t) + 1, o, s, d);
    }
    return rows;
}

}  // namespace teleop::experiment
