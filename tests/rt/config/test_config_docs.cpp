// docs/config.md is kept in step with the schema (rt/config/schema.cpp, the one home of the keys
// and their ranges): every key the parser accepts has a row; a number key's range column says
// exactly what the parser enforces, relations included, and its default column starts with the
// default the code has.
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "rt/config/config.hpp"
// cmocka.h defines fail() as a macro: include it after the standard headers.
#include "tests/support/md_table.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop::config;

namespace {

std::string slurp(const char* path) {
    std::ifstream in(path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

using teleop::test::cells;
using teleop::test::trim;

// The row of `key`: "| `key` | type | range | unit | default | meaning |".
std::vector<std::string> row_of(const std::string& doc, const std::string& key) {
    const std::string head = "| `" + key + "` |";
    std::istringstream in(doc);
    std::string line;
    while (std::getline(in, line))
        if (line.rfind(head, 0) == 0) return cells(line);
    return {};
}

}  // namespace

static void every_key_has_a_row_with_its_range_and_default(void**) {
    const std::string doc = slurp("docs/config.md");
    assert_false(doc.empty());
    int n = 0, numbers = 0;
    std::string wrong;  // every mismatch, so one run lists all the rows to fix
    for (const KeyDoc& k : key_docs()) {
        ++n;
        const std::vector<std::string> c = row_of(doc, k.key);
        if (c.size() != 6) {
            wrong += "no row \"| `" + k.key + "` | type | range | unit | default | meaning |\"\n";
            continue;
        }
        if (c[2] != k.range) wrong += "`" + k.key + "` range column says \"" + c[2] + "\", the parser enforces \"" + k.range + "\"\n";
        if (k.default_value.empty()) continue;
        ++numbers;
        if (c[4].rfind(k.default_value, 0) != 0 || (c[4].size() > k.default_value.size() && c[4][k.default_value.size()] != ' '))
            wrong += "`" + k.key + "` default column says \"" + c[4] + "\", the code's default is " + k.default_value + "\n";
    }
    if (!wrong.empty()) fail_msg("docs/config.md:\n%s", wrong.c_str());
    assert_true(n > 75);
    assert_true(numbers > 55);
}

// The relations the range column shows, and the hardware limits, are explained in the text.
static void relations_and_hardware_limits_are_explained(void**) {
    const std::string doc = slurp("docs/config.md");
    for (const char* s : {"## Ranges and relations", "19.6 N", "8.9 N", "is outside"})
        if (doc.find(s) == std::string::npos) fail_msg("docs/config.md does not mention \"%s\"", s);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(every_key_has_a_row_with_its_range_and_default),
        cmocka_unit_test(relations_and_hardware_limits_are_explained),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
