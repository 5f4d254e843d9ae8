// A reduced `teleop-experiment all` on the full stack (one participant, no large N, no sweeps,
// the staircase started at Δk_p = 200 °/m, fixed seed): the structure of what it produced, never
// the paper's numbers. Every presentation finished, σ was fitted, both staircases ran by their
// rules to three reversals, both mappings ran five identification trials, the session record
// reads back, the summary has the keys.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <unistd.h>

#include "tests/support/objects_file.hpp"
#include "tools/experiment/session_io.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;

namespace {

std::map<std::string, std::string> read_summary(const std::string& path) {
    std::map<std::string, std::string> m;
    std::ifstream f(path);
    for (std::string line; std::getline(f, line);) {
        const auto c = line.find(": ");
        if (c != std::string::npos) m[line.substr(0, c)] = line.substr(c + 2);
    }
    return m;
}

void reduced_run(void**) {
    char dir[] = "/tmp/teleop-exp-XXXXXX";
    assert_non_null(mkdtemp(dir));
    const std::string cmd = test::source_tree() + "/build/bin/teleop-experiment all --participants 1 --large 0 --no-sweeps "
                            "--bank-seeds 1 --staircase-start 200 --seed 3 --out " + dir + " > " + dir + "/log.txt 2>&1";
    const int rc = std::system(cmd.c_str());
    std::system((std::string("cat ") + dir + "/log.txt").c_str());
    assert_int_equal(rc, 0);
    auto s = read_summary(std::string(dir) + "/summary.txt");
    auto num = [&](const char* k) {
        if (!s.count(k)) std::printf("missing key %s\n", k);
        assert_true(s.count(k) == 1);
        return std::atof(s[k].c_str());
    };
    assert_true(num("bank_presentations_failed") == 0);
    assert_true(num("live_presentations_failed") == 0);
    assert_true(num("live_presentations") > 20);
    assert_true(num("model_sigma") > 0 && std::isfinite(num("model_sigma")));
    assert_true(num("exp1_participants") == 1);
    assert_true(num("exp1_staircases") == 2);
    assert_true(num("exp1_staircases_converged") == 2);
    assert_true(num("exp1_staircase_rule_violations") == 0);
    assert_true(std::isfinite(num("exp1_kmrc_mean")));
    (void)num("exp1_fit_converged");
    assert_true(num("exp2_variable_participants") == 1);
    assert_true(num("exp2_constant_participants") == 1);
    for (const char* k : {"exp2_variable_min_rate", "exp2_constant_max_rate", "exp2_variable_all_correct",
                          "exp2_constant_all_correct", "felt_km_min_neighbour_change_variable",
                          "felt_km_min_neighbour_change_constant"})
        assert_true(std::isfinite(num(k)));
    // the session record, read back as the analysis reads it
    std::vector<experiment::TrialRow> rows;
    std::string error;
    assert_true(experiment::read_sessions(std::string(dir) + "/sessions-rig", &rows, &error));
    std::map<std::string, int> identification;
    int staircase = 0;
    for (const auto& r : rows) {
        assert_int_equal(r.participant, 1);
        if (r.phase == "identification") ++identification[r.mapping];
        if (r.phase == "staircase") ++staircase;
    }
    assert_int_equal(identification["variable"], 5);
    assert_int_equal(identification["constant"], 5);
    assert_true(staircase >= 2 * 4);  // three reversals take at least four trials per staircase
    for (const char* png : {"fig8_rig.png", "fig10.png", "fig11_rig.png", "felt_km.png"})
        assert_true(std::filesystem::exists(std::string(dir) + "/" + png));
    std::filesystem::remove_all(dir);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(reduced_run)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
