// The trial record (tools/experiment/session_record.hpp): docs/station.md's column table is the
// record's column list, in order, with the same kinds and meanings; a row survives csv_row ->
// parse_row unchanged; the text rule and the parser refuse what would break the CSV.
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "tests/support/md_table.hpp"
#include "tests/system/sys_files.hpp"
#include "tools/experiment/session_record.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop::experiment;

static void the_doc_table_is_the_record(void**) {
    std::ifstream in(sys_test::repo_root() + "/docs/station.md");
    assert_true(static_cast<bool>(in));
    std::vector<std::vector<std::string>> rows;
    std::string line;
    bool in_table = false;
    while (std::getline(in, line)) {
        if (line.rfind("| column | kind | meaning |", 0) == 0) { in_table = true; continue; }
        if (!in_table) continue;
        if (line.rfind("|", 0) != 0) break;
        if (line.rfind("| ---", 0) == 0) continue;
        rows.push_back(teleop::test::cells(line));
    }
    const auto cols = trial_columns();
    if (rows.size() != cols.size()) fail_msg("docs/station.md lists %zu columns, the record has %zu", rows.size(), cols.size());
    for (std::size_t i = 0; i < cols.size(); ++i) {
        const std::string name = "`" + std::string(cols[i].name) + "`";
        if (rows[i].size() < 3 || rows[i][0] != name || rows[i][1] != cols[i].kind || rows[i][2] != cols[i].meaning)
            fail_msg("docs/station.md row %zu is not column %s (%s): %s", i + 1, cols[i].name, cols[i].kind, cols[i].meaning);
    }
}

static void a_row_round_trips(void**) {
    TrialRecord r;
    r.trial = 12, r.experiment = "exp1", r.phase = "staircase", r.block = 1, r.mapping = "constant", r.object = "tennis-ball";
    r.kp_reference_deg_per_m = 400.0, r.kp_comparison_deg_per_m = 437.5, r.ks_paper = 0.1 + 0.2;  // not a short decimal
    r.answer = "second", r.correct = 1, r.response_s = 1.25, r.t_start_unix_ns = 1797366952983000000, r.t_end_unix_ns = 1797366955375022737;
    r.source = "simulated";
    assert_string_equal(check(r).c_str(), "");
    std::string line = csv_row(r);
    assert_int_equal(line.back(), '\n');
    line.pop_back();
    TrialRecord back;
    std::string why;
    if (!parse_row(line, back, &why)) fail_msg("%s", why.c_str());
    assert_true(back.ks_paper == r.ks_paper && back.kp_comparison_deg_per_m == 437.5 && back.t_end_unix_ns == r.t_end_unix_ns);
    assert_string_equal(back.answer.c_str(), "second");
    assert_string_equal(csv_row(back).c_str(), csv_row(r).c_str());
    // a real column with none
    r.kp_reference_deg_per_m = NAN;
    line = csv_row(r);
    assert_non_null(strstr(line.c_str(), "constant,tennis-ball,,437.5,0,"));
    assert_true(parse_row(line.substr(0, line.size() - 1), back, &why) && std::isnan(back.kp_reference_deg_per_m));
}

static void what_would_break_the_csv_is_refused(void**) {
    TrialRecord r;
    r.object = "toy egg, broken";
    assert_non_null(strstr(check(r).c_str(), "column object"));
    r.object = "toy-egg";
    r.answer = "\"quoted\"";
    assert_non_null(strstr(check(r).c_str(), "column answer"));
    TrialRecord back;
    std::string why;
    assert_false(parse_row("1,exp2", back, &why));
    assert_non_null(strstr(why.c_str(), "missing column"));
    r.answer = "toy-egg";
    std::string line = csv_row(r);
    line.pop_back();
    assert_false(parse_row(line + ",extra", back, &why));
    assert_non_null(strstr(why.c_str(), "more columns"));
    assert_false(parse_row("x" + line, back, &why));
    assert_non_null(strstr(why.c_str(), "column trial"));
    assert_string_equal(csv_header().substr(0, 23).c_str(), "trial,experiment,phase,");
}

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test(the_doc_table_is_the_record),
        cmocka_unit_test(a_row_round_trips),
        cmocka_unit_test(what_would_break_the_csv_is_refused),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
