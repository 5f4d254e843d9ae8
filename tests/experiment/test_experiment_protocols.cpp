// The staircase's rules, the participant model, the two procedures and the record, on synthetic
// presentations (a felt K_m proportional to k_p): structure, never the paper's numbers.
#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <unistd.h>

#include "tools/experiment/bank.hpp"
#include "tools/experiment/protocols.hpp"
#include "tools/experiment/record.hpp"
#include "tools/experiment/session_io.hpp"
#include "tools/experiment/stats.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop::experiment;

namespace {

// 1-up 1-down: down a step after a correct answer, up after a wrong one, clamped; the run ends at
// the third reversal and K_MRC is the mean of the three reversal levels over the reference.
void staircase_rules(void**) {
    Staircase s;  // start 400, step 40, reference 400
    const bool answers[] = {true, true, true, false, false, true, false};
    const double levels[] = {400, 360, 320, 280, 320, 360, 320};
    for (std::size_t i = 0; i < std::size(answers); ++i) {
        assert_false(s.done());
        assert_true(s.delta() == levels[i]);
        s.record(answers[i]);
    }
    // turns at 280 (down->up), 360 (up->down), 320 (down->up)
    assert_true(s.done() && s.converged());
    assert_int_equal(s.trials(), 7);
    assert_int_equal(static_cast<int>(s.reversal_levels().size()), 3);
    assert_true(std::fabs(s.kmrc() - (280 + 360 + 320) / 3.0 / 400) < 1e-12);
    Staircase low({400, 40, 80, 40, 800, 3, 60});
    low.record(true);
    low.record(true);  // would go to 0: held at one step
    assert_true(low.delta() == 40);
    Staircase never({400, 40, 400, 40, 800, 3, 5});
    for (int i = 0; i < 10 && !never.done(); ++i) never.record(true);
    assert_true(never.done() && !never.converged());
    assert_true(std::isnan(never.kmrc()));
}

// The synthetic rig: K_m = 0.3 * k_p * K_s(object), each grasp with 2 % spread, one second.
struct Synthetic {
    std::mt19937_64 rng{5};
    int calls = 0;
    Shown operator()(const Stimulus& s) {
        ++calls;
        const double ks = s.object == "doll" ? 250 : s.object == "ocean" ? 320 : s.object == "tennis" ? 560 : 730;
        const double kp = s.mapping == "variable" ? std::max(100.0, 1.5 * (ks - 400) + 400) : s.kp;
        std::normal_distribution<double> n(0, 0.02);
        Shown out;
        for (int g = 0; g < s.grasps; ++g) {
            out.felt.k_m.push_back(1e-3 * kp * ks * std::exp(n(rng)));
            out.felt.duration_s.push_back(1.0);
        }
        out.kp_deg_per_m = kp;
        out.ok = true;
        return out;
    }
};

void exp1_every_trial_by_the_rules(void**) {
    Synthetic rig;
    Participant p({0.3}, 11);
    const std::vector<TrialRow> rows = run_exp1(p, "ocean", {}, [&](const Stimulus& s) { return rig(s); }, {1, "rig", 3});
    assert_true(!rows.empty());
    assert_int_equal(rig.calls, 2 * static_cast<int>(rows.size()));  // a reference and a comparison per trial
    int reversals = 0, dir = 0;
    std::set<int> intervals;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const TrialRow& r = rows[i];
        assert_int_equal(r.trial, static_cast<int>(i) + 1);
        assert_true(r.grasps == 6);
        intervals.insert(r.comparison_interval);
        assert_true(r.correct == (r.answer == std::to_string(r.comparison_interval)));
        if (i + 1 < rows.size()) {
            const double next = rows[i + 1].delta_kp;
            assert_true(next == std::max(0.0, r.delta_kp + (r.correct ? -40 : 40)));
            const int d = r.correct ? -1 : 1;
            if (dir && d != dir) ++reversals;
            dir = d;
        }
    }
    const int d = rows.back().correct ? -1 : 1;
    reversals += dir && d != dir;
    assert_int_equal(reversals, 3);  // it stopped at the third reversal, not before or after
    assert_int_equal(static_cast<int>(intervals.size()), 2);  // both orders were used
}

void exp2_training_then_five_trials(void**) {
    Synthetic rig;
    const ObjectSet objects{"doll", "ocean", "tennis", "egg"};
    for (const char* mapping : {"variable", "constant"}) {
        Participant p({0.3}, 12);
        const std::vector<TrialRow> rows = run_exp2(p, mapping, objects, {}, [&](const Stimulus& s) { return rig(s); }, {2, "rig", 4});
        int tests = 0, passed = 0;
        std::vector<std::string> shown;
        for (const TrialRow& r : rows) {
            assert_string_equal(r.mapping.c_str(), mapping);
            if (r.phase == "training-test") {
                ++tests;
                passed += r.correct;
                assert_true(r.object == "ocean" || r.object == "tennis");
                assert_int_equal(shown.size(), 0);  // training comes first
            } else {
                assert_string_equal(r.phase.c_str(), "identification");
                shown.push_back(r.object);
                assert_true(r.grasps >= 1 && r.grasps <= 8);
                assert_true(r.time_s == r.grasps * 1.0);
            }
        }
        assert_true(tests >= 1 && passed <= 1);
        assert_int_equal(shown.size(), 5);
        std::set<std::string> distinct(shown.begin(), shown.end());
        assert_int_equal(distinct.size(), 4);  // every object, one of them twice
    }
}

// Without noise the model is exact: the stiffer interval, and the remembered objects.
void noiseless_participant(void**) {
    Participant p({0.0}, 1);
    assert_int_equal(p.choose_stiffer({{100, 100}, {1, 1}}, {{101, 101}, {1, 1}}).answer, 2);
    assert_int_equal(p.choose_stiffer({{101}, {1}}, {{100}, {1}}).answer, 1);
    p.train(1, {{100, 100, 100}, {}});
    p.train(2, {{400}, {}});
    const auto proto = p.prototypes();
    assert_true(std::fabs(proto[0] - (std::log(100) - std::log(1.7))) < 1e-12);
    assert_true(std::fabs(proto[3] - (std::log(400) + std::log(1.7))) < 1e-12);
    for (int o = 0; o < 4; ++o) {
        const double k = std::exp(proto[static_cast<std::size_t>(o)]);
        const Decision d = p.identify({{k, k, k}, {1, 1, 1}}, {0, 1, 2, 3});
        assert_int_equal(d.answer, o);
        assert_int_equal(d.grasps, 1);  // no noise: decided at the first grasp
    }
    // an invalid grasp costs its time and carries nothing
    const Decision d = p.identify({{0, 100}, {2, 3}}, {0, 1, 2, 3});
    assert_int_equal(d.answer, 1);
    assert_int_equal(d.grasps, 2);
    assert_true(d.time_s == 5);
}

// With a rig that feels exactly k_p, σ has a closed form: P = Φ(ln 1.7 / (σ·√(2/g))).
void sigma_fit_recovers_the_closed_form(void**) {
    const std::vector<double> ref(1, 100.0), cmp(1, 170.0);
    const int g = 3;
    const double sigma = fit_sigma({{ref, cmp}}, 0.91, g, 40000);
    const double closed = std::log(1.7) / (std::sqrt(2.0 / g) * normal_quantile(0.91));
    std::printf("fitted sigma %.4f, closed form %.4f\n", sigma, closed);
    assert_true(std::fabs(sigma - closed) < 0.02 * closed);
    assert_true(fit_sigma({{ref, ref}}, 0.91, g) == 0.0);  // nothing to detect: no σ reaches 91 %
    assert_true(std::isnan(fit_sigma({{ref, {}}}, 0.91, g)));
}

void bank_draws_recorded_runs(void**) {
    FeltBank b;
    b.add(bank_key("ocean", "variable", 0), {237, 291, {76, 77, 0}, {4, 4, 4}});
    std::mt19937_64 rng(3);
    const Shown s = b.draw({"ocean", "variable", 400, 8}, rng);
    assert_true(s.ok);
    assert_int_equal(s.felt.k_m.size(), 8);
    for (double k : s.felt.k_m) assert_true(k == 76 || k == 77 || k == 0);
    assert_false(b.draw({"ocean", "constant", 400, 3}, rng).ok);  // never recorded
    assert_int_equal(b.pooled_km(bank_key("ocean", "variable", 0)).size(), 2);
}

void record_round_trip(void**) {
    char path[] = "/tmp/teleop-trials-XXXXXX";
    const int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    TrialRow r;
    r.experiment = "exp2"; r.source = "rig"; r.participant = 3; r.mapping = "variable"; r.object = "toy-egg";
    r.phase = "identification"; r.trial = 5; r.answer = "tennis-ball"; r.grasps = 4; r.time_s = 12.5; r.felt_km = 293.1;
    std::string error;
    assert_true(write_trials(path, {r, r}, &error));
    std::vector<TrialRow> back;
    assert_true(read_trials(path, &back, &error));
    assert_int_equal(back.size(), 2);
    assert_string_equal(csv_row(back[1]).c_str(), csv_row(r).c_str());
    std::FILE* f = std::fopen(path, "w");
    std::fprintf(f, "experiment,source\nexp1,rig\n");
    std::fclose(f);
    assert_false(read_trials(path, &back, &error));
    std::printf("%s\n", error.c_str());
    assert_true(error.find("no column 'participant'") != std::string::npos);
    std::remove(path);
}

// The simulated rows in the station's session record and back: what the analysis needs survives.
void session_record_round_trip(void**) {
    Synthetic rig;
    Participant p({0.3}, 13);
    std::vector<TrialRow> rows = run_exp1(p, "ocean", {}, [&](const Stimulus& s) { return rig(s); }, {7, "rig", 5});
    const std::size_t n1 = rows.size();
    for (const TrialRow& r : run_exp2(p, "constant", {"doll", "ocean", "tennis", "egg"}, {}, [&](const Stimulus& s) { return rig(s); }, {7, "rig", 6}))
        rows.push_back(r);
    char dir[] = "/tmp/teleop-sessions-XXXXXX";
    assert_non_null(mkdtemp(dir));
    std::string error;
    assert_true(write_sessions(std::string(dir) + "/s", rows, 1, &error));
    std::vector<TrialRow> back;
    assert_true(read_sessions(std::string(dir) + "/s", &back, &error));
    assert_int_equal(back.size(), rows.size());
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const TrialRow &a = rows[i], &b = back[i];
        assert_int_equal(b.participant, 7);
        assert_string_equal(a.phase.c_str(), b.phase.c_str());
        assert_string_equal(a.object.c_str(), b.object.c_str());
        assert_string_equal(a.mapping.c_str(), b.mapping.c_str());
        assert_int_equal(a.correct, b.correct);
        assert_true(std::fabs(a.time_s - b.time_s) < 1e-6);
        if (i < n1) {
            assert_true(a.delta_kp == b.delta_kp && a.reference_kp == b.reference_kp);
            assert_int_equal(a.comparison_interval, b.comparison_interval);
            assert_string_equal(a.answer.c_str(), b.answer.c_str());
        } else {
            assert_string_equal(a.answer.c_str(), b.answer.c_str());
        }
    }
    // a file that is not a session record is refused, naming it
    std::FILE* f = std::fopen((std::string(dir) + "/s/p0007/trials.csv").c_str(), "w");
    std::fprintf(f, "trial,experiment\n1,exp1\n");
    std::fclose(f);
    assert_false(read_sessions(std::string(dir) + "/s", &back, &error));
    std::printf("%s\n", error.c_str());
    assert_true(error.find("header") != std::string::npos);
    std::system((std::string("rm -rf ") + dir).c_str());
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(staircase_rules), cmocka_unit_test(exp1_every_trial_by_the_rules),
        cmocka_unit_test(exp2_training_then_five_trials), cmocka_unit_test(noiseless_participant),
        cmocka_unit_test(sigma_fit_recovers_the_closed_form), cmocka_unit_test(bank_draws_recorded_runs),
        cmocka_unit_test(record_round_trip), cmocka_unit_test(session_record_round_trip)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
