#include "tools/experiment/procedure.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::experiment {

std::uint64_t block_seed(std::uint64_t seed, std::size_t block) { return seed + 0x9E3779B97F4A7C15ull * block; }

std::optional<Procedure> Procedure::make(const ProcedureSpec& spec, const ProcedureConfig& cfg, std::string* why) {
    Procedure pr;
    pr.cfg_ = cfg;
    pr.experiment_ = spec.experiment;
    pr.seed_ = spec.seed;
    if (spec.experiment == "exp1") {
        if (!spec.object.empty()) {
            if (!valid_text(spec.object)) return *why = "object: the staircase's object, 1..63 characters of [A-Za-z0-9_.+-]", std::nullopt;
            pr.cfg_.exp1_object = spec.object;
        }
        pr.mapping_order_ = {"constant"};
        pr.rng_.seed(pr.seed_);
        pr.staircase_ = Staircase(pr.cfg_.staircase);
        pr.begin_exp1_trial();
    } else if (spec.experiment == "exp2") {
        if (spec.mapping_order.empty()) return *why = "mapping_order: an array of \"constant\" / \"variable\"", std::nullopt;
        for (const std::string& m : spec.mapping_order)
            if (m != "constant" && m != "variable") return *why = "mapping_order: an array of \"constant\" / \"variable\"", std::nullopt;
        pr.mapping_order_ = spec.mapping_order;
        pr.begin_block();
    } else {
        return *why = "experiment: \"exp1\" or \"exp2\"", std::nullopt;
    }
    pr.step_ = 1;
    return pr;
}

// run_exp1's trial: the comparison's interval drawn, then the two presentations.
void Procedure::begin_exp1_trial() {
    cmp_interval_ = std::bernoulli_distribution(0.5)(rng_) ? 1 : 2;
    const double ref = cfg_.staircase.reference_kp, cmp = staircase_.comparison_kp();
    for (int i = 1; i <= 2; ++i) {
        Presentation s;
        s.phase = "staircase";
        s.mapping = "constant";
        s.object = cfg_.exp1_object;
        s.kp_deg_per_m = i == cmp_interval_ ? cmp : ref;
        s.grasps = 3;
        s.interval = i;
        if (i == 2) s.choices = {"first", "second"};
        queue_.push_back(s);
    }
}

void Procedure::begin_block() {
    rng_.seed(block_seed(seed_, block_));
    round_ = 0;
    begin_round();
}

// run_exp2's training round: the pair's order drawn, then the test trial's object.
void Procedure::begin_round() {
    ++round_;
    std::array<int, 2> pair = kTraining;
    if (std::bernoulli_distribution(0.5)(rng_)) std::swap(pair[0], pair[1]);
    const int test = kTraining[std::bernoulli_distribution(0.5)(rng_) ? 1 : 0];
    Presentation s;
    s.block = static_cast<std::uint32_t>(block_ + 1);
    s.mapping = mapping_order_[block_];
    for (int o : pair) {
        s.phase = "training";
        s.object = cfg_.objects[static_cast<std::size_t>(o)];
        s.grasps = cfg_.exp2.training_grasps;
        s.labelled = true;
        queue_.push_back(s);
    }
    s.phase = "training-test";
    s.object = cfg_.objects[static_cast<std::size_t>(test)];
    s.grasps = 0;  // as many as the participant wants
    s.labelled = false;
    for (int o : kTraining) s.choices.push_back(cfg_.objects[static_cast<std::size_t>(o)]);
    queue_.push_back(s);
}

void Procedure::begin_identification() {
    const std::vector<int> order = identification_order(cfg_.exp2.identification_trials, rng_);
    Presentation s;
    s.phase = "identification";
    s.block = static_cast<std::uint32_t>(block_ + 1);
    s.mapping = mapping_order_[block_];
    s.grasps = 0;
    s.choices.assign(cfg_.objects.begin(), cfg_.objects.end());
    for (int o : order) {
        s.object = cfg_.objects[static_cast<std::size_t>(o)];
        queue_.push_back(s);
    }
}

void Procedure::advance() {
    queue_.erase(queue_.begin());
    if (queue_.empty()) {
        if (++block_ < mapping_order_.size()) begin_block();
        else done_ = true;
    }
    if (!done_) ++step_;
}

bool Procedure::next(std::string* why) {
    if (done_) return *why = "the procedure is over: end the session", false;
    if (!current().choices.empty()) return *why = "this presentation (" + current().phase + ") asks for an answer, not next", false;
    queue_.erase(queue_.begin());  // a presentation that asks nothing is never the last of its group
    ++step_;
    return true;
}

bool Procedure::answer(const std::string& a, TrialRecord* r, std::string* why) {
    if (done_) return *why = "the procedure is over: end the session", false;
    const Presentation s = current();
    if (s.choices.empty()) return *why = "this presentation (" + s.phase + ", " + s.object + ") asks for no answer: next once it was felt", false;
    if (std::find(s.choices.begin(), s.choices.end(), a) == s.choices.end()) {
        std::string list;
        for (const std::string& c : s.choices) list += (list.empty() ? "" : ", ") + c;
        return *why = "answer '" + a + "' is not one of this trial's: " + list, false;
    }
    r->experiment = experiment_;
    r->phase = s.phase;
    r->block = s.block;
    r->mapping = s.mapping;
    r->object = s.object;
    r->answer = a;
    if (experiment_ == "exp1") {
        r->kp_reference_deg_per_m = cfg_.staircase.reference_kp;
        r->kp_comparison_deg_per_m = staircase_.comparison_kp();
        r->comparison_first = cmp_interval_ == 1 ? 1 : 0;
        const bool correct = (a == "first" ? 1 : 2) == cmp_interval_;
        r->correct = correct ? 1 : 0;
        staircase_.record(correct);
        queue_.erase(queue_.begin());
        if (staircase_.done()) done_ = true;
        else begin_exp1_trial(), ++step_;
        return true;
    }
    r->kp_reference_deg_per_m = NAN;
    r->kp_comparison_deg_per_m = s.mapping == "constant" ? s.kp_deg_per_m : NAN;  // the station puts what the box ran
    r->comparison_first = -1;
    r->correct = a == s.object ? 1 : 0;
    if (s.phase == "training-test") {
        queue_.erase(queue_.begin());  // the round's last presentation
        if (r->correct || round_ >= cfg_.exp2.max_training_rounds) begin_identification();
        else begin_round();
        ++step_;
        return true;
    }
    advance();
    return true;
}

bool Procedure::replay(const std::vector<TrialRecord>& rows, std::string* why) {
    for (const TrialRecord& row : rows) {
        while (!done_ && current().choices.empty()) next(why);
        if (done_) return *why = "trial " + std::to_string(row.trial) + " is recorded after the procedure's end", false;
        if (current().object != row.object || current().phase != row.phase)
            return *why = "recorded trial " + std::to_string(row.trial) + " (" + row.phase + ", " + row.object +
                          ") is not what this seed presents there (" + current().phase + ", " + current().object +
                          "): was the session started with other settings?", false;
        TrialRecord r;
        if (!answer(row.answer, &r, why)) return *why = "recorded trial " + std::to_string(row.trial) + ": " + *why, false;
    }
    return true;
}

}  // namespace teleop::experiment
