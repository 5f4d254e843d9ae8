// The procedure the station leads a real participant through (tools/experiment/procedure.hpp)
// against the simulated runs' own procedures (run_exp1, run_exp2): the simulated participant
// answers both, on the same synthetic presentations (felt K_m per object, proportional to k_p)
// and the same seed, and the trials must be the same ones in the same order with the same
// answers. Then: a resumed session's replay lands where the session stood, and the steps a
// person could get wrong (an answer where none is asked, a choice not offered) are refused.
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "tools/experiment/procedure.hpp"
#include "tools/experiment/protocols.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop::experiment;

namespace {

const ObjectSet kObjectsSet{"plush-doll", "ocean-ball", "tennis-ball", "toy-egg"};

int index_of(const std::string& object) {
    for (int i = 0; i < kObjects; ++i)
        if (kObjectsSet[static_cast<std::size_t>(i)] == object) return i;
    return -1;
}

// Deterministic presentations: what was felt depends only on what was presented.
Felt felt_of(const std::string& object, const std::string& mapping, double kp, int grasps) {
    const double base[] = {150.0, 320.0, 700.0, 1500.0};
    const int i = index_of(object);
    const double k = (i >= 0 ? base[i] : 320.0) * kp / 400.0 * (mapping == "variable" ? 1.1 : 1.0);
    Felt f;
    for (int g = 0; g < grasps; ++g) f.k_m.push_back(k * (1.0 + 0.01 * g)), f.duration_s.push_back(1.0);
    return f;
}
Shown present(const Stimulus& s) {
    Shown out;
    out.felt = felt_of(s.object, s.mapping, s.kp, s.grasps);
    out.kp_deg_per_m = s.kp;
    out.ok = true;
    return out;
}

// The simulated participant through the station's procedure, as a person would be led.
std::vector<TrialRecord> lead(Procedure& pr, Participant& p, std::size_t stop_after = SIZE_MAX) {
    std::vector<TrialRecord> out;
    Felt first;
    std::uint32_t block = 0;
    std::string why;
    while (!pr.done() && out.size() < stop_after) {
        const Presentation s = pr.current();
        if (s.block != block) block = s.block, p.forget();  // run_exp2 starts each mapping afresh
        const int grasps = s.phase == "staircase" ? p.config().grasps_2afc
                           : s.phase == "training" ? s.grasps : p.config().max_grasps;
        const Felt f = felt_of(s.object, s.mapping, s.kp_deg_per_m, grasps);
        std::string a;
        if (s.phase == "staircase" && s.interval == 1) first = f;
        else if (s.phase == "staircase") a = p.choose_stiffer(first, f).answer == 1 ? "first" : "second";
        else if (s.phase == "training") p.train(index_of(s.object), f);
        else {
            std::vector<int> candidates;
            for (const std::string& c : s.choices) candidates.push_back(index_of(c));
            const int d = p.identify(f, candidates).answer;
            if (d < 0) fail_msg("the participant named no object");
            a = kObjectsSet[static_cast<std::size_t>(d)];
        }
        if (s.choices.empty()) {
            if (!pr.next(&why)) fail_msg("next: %s", why.c_str());
            continue;
        }
        TrialRecord r;
        if (!pr.answer(a, &r, &why)) fail_msg("answer %s: %s", a.c_str(), why.c_str());
        out.push_back(r);
    }
    return out;
}

ProcedureConfig config() {
    ProcedureConfig c;
    c.objects = kObjectsSet;
    return c;
}

void exp1_is_run_exp1(void**) {
    for (std::uint64_t seed : {1u, 7u, 42u}) {
        Participant sim(ParticipantConfig{}, 100 + seed), led(ParticipantConfig{}, 100 + seed);
        const std::vector<TrialRow> rows = run_exp1(sim, "ocean-ball", StaircaseConfig{}, present, RunContext{0, "rig", seed});
        std::string why;
        auto pr = Procedure::make({"exp1", seed, {}, "ocean-ball"}, config(), &why);
        if (!pr) fail_msg("%s", why.c_str());
        const std::vector<TrialRecord> recs = lead(*pr, led);
        assert_int_equal(recs.size(), rows.size());
        for (std::size_t i = 0; i < rows.size(); ++i) {
            assert_string_equal(recs[i].phase.c_str(), "staircase");
            assert_string_equal(recs[i].object.c_str(), "ocean-ball");
            assert_true(recs[i].kp_comparison_deg_per_m - recs[i].kp_reference_deg_per_m == rows[i].delta_kp);
            assert_int_equal(recs[i].comparison_first, rows[i].comparison_interval == 1 ? 1 : 0);
            assert_string_equal(recs[i].answer.c_str(), rows[i].answer == "1" ? "first" : "second");
            assert_int_equal(recs[i].correct, rows[i].correct);
        }
        std::printf("exp1 seed %llu: %zu trials, the same as run_exp1's\n", static_cast<unsigned long long>(seed), rows.size());
    }
}

void exp2_is_run_exp2(void**) {
    const std::vector<std::string> order{"variable", "constant"};
    for (std::uint64_t seed : {3u, 7u, 11u}) {
        for (const double sigma : {0.05, 0.6}) {  // a participant who passes at once, one who needs rounds
            ParticipantConfig pc;
            pc.sigma = sigma;
            Participant sim(pc, seed), led(pc, seed);
            std::vector<TrialRow> rows;
            for (std::size_t b = 0; b < order.size(); ++b)
                for (const TrialRow& r : run_exp2(sim, order[b], kObjectsSet, Exp2Config{}, present, RunContext{0, "rig", block_seed(seed, b)}))
                    rows.push_back(r);
            std::string why;
            auto pr = Procedure::make({"exp2", seed, order, ""}, config(), &why);
            if (!pr) fail_msg("%s", why.c_str());
            const std::vector<TrialRecord> recs = lead(*pr, led);
            assert_int_equal(recs.size(), rows.size());
            int rounds = 0;
            for (std::size_t i = 0; i < rows.size(); ++i) {
                assert_string_equal(recs[i].phase.c_str(), rows[i].phase.c_str());
                assert_string_equal(recs[i].mapping.c_str(), rows[i].mapping.c_str());
                assert_string_equal(recs[i].object.c_str(), rows[i].object.c_str());
                assert_string_equal(recs[i].answer.c_str(), rows[i].answer.c_str());
                assert_int_equal(recs[i].correct, rows[i].correct);
                assert_int_equal(recs[i].block, recs[i].mapping == order[0] ? 1 : 2);
                rounds += rows[i].phase == "training-test";
            }
            std::printf("exp2 seed %llu sigma %.2f: %zu trials (%d training tests), the same as run_exp2's\n",
                        static_cast<unsigned long long>(seed), sigma, rows.size(), rounds);
        }
    }
}

// A resumed session: the recorded answers replayed land on the presentation that came next.
void replay_resumes_where_it_stood(void**) {
    std::string why;
    ParticipantConfig pc;
    pc.sigma = 0.6;
    for (std::size_t k : {0u, 1u, 3u, 6u}) {
        Participant p(pc, 5);
        auto pr = Procedure::make({"exp2", 5, {"constant", "variable"}, ""}, config(), &why);
        const std::vector<TrialRecord> done = lead(*pr, p, k);
        auto again = Procedure::make({"exp2", 5, {"constant", "variable"}, ""}, config(), &why);
        if (!again->replay(done, &why)) fail_msg("replay of %zu: %s", k, why.c_str());
        assert_string_equal(again->current().object.c_str(), pr->current().object.c_str());
        assert_string_equal(again->current().phase.c_str(), pr->current().phase.c_str());
        assert_int_equal(again->current().block, pr->current().block);
        assert_int_equal(again->step(), pr->step());
    }
    // a record the seed would not have presented is refused, named
    Participant p(pc, 5);
    auto pr = Procedure::make({"exp2", 5, {"constant"}, ""}, config(), &why);
    std::vector<TrialRecord> done = lead(*pr, p, 2);
    done[1].object = done[1].object == "toy-egg" ? "plush-doll" : "toy-egg";
    auto again = Procedure::make({"exp2", 5, {"constant"}, ""}, config(), &why);
    assert_false(again->replay(done, &why));
    assert_non_null(strstr(why.c_str(), "is not what this seed presents"));
}

void wrong_steps_are_refused(void**) {
    std::string why;
    auto pr = Procedure::make({"exp2", 1, {"constant"}, ""}, config(), &why);
    assert_true(pr.has_value());
    TrialRecord r;
    assert_string_equal(pr->current().phase.c_str(), "training");
    assert_true(pr->current().labelled);
    assert_false(pr->answer("ocean-ball", &r, &why));
    assert_non_null(strstr(why.c_str(), "asks for no answer"));
    assert_true(pr->next(&why) && pr->next(&why));
    assert_string_equal(pr->current().phase.c_str(), "training-test");
    assert_false(pr->current().labelled);
    assert_int_equal(pr->current().choices.size(), 2);  // the two training objects
    assert_false(pr->next(&why));
    assert_non_null(strstr(why.c_str(), "asks for an answer"));
    assert_false(pr->answer("toy-egg", &r, &why));  // not a training object
    assert_non_null(strstr(why.c_str(), "not one of this trial's: ocean-ball, tennis-ball"));
    assert_false(Procedure::make({"exp3", 1, {}, ""}, config(), &why).has_value());
    assert_false(Procedure::make({"exp2", 1, {"sideways"}, ""}, config(), &why).has_value());
    assert_false(Procedure::make({"exp1", 1, {}, "a ball"}, config(), &why).has_value());
}

}  // namespace

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test(exp1_is_run_exp1),
        cmocka_unit_test(exp2_is_run_exp2),
        cmocka_unit_test(replay_resumes_where_it_stood),
        cmocka_unit_test(wrong_steps_are_refused),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
