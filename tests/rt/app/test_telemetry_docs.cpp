// docs/teleopd.md's telemetry field tables are kept in step with the records' one declaration
// (rt/app/telemetry_records.hpp): each channel's table lists exactly its published fields, in
// layout order, each with its unit and meaning; and the schemas teleopd writes carry the same
// fields, each at its member's offset inside a struct of the layout telemetry readers know.
#include <cstddef>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "rt/app/telemetry.hpp"
// cmocka.h defines fail() as a macro: include it after the standard headers.
#include "tests/support/md_table.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;

namespace {

using teleop::test::cells;
using teleop::test::trim;

std::string row_of(const app::FieldDoc& d) {
    return "| `" + d.field + "` | " + (d.unit.empty() ? "" : d.unit + " ") + "| " + d.meaning + " |";
}

// Channel -> its table's rows (cells), read under the heading "### Channel `NAME`".
std::map<std::string, std::vector<std::vector<std::string>>> doc_tables(const char* path) {
    std::ifstream in(path);
    std::map<std::string, std::vector<std::vector<std::string>>> out;
    std::string line, channel;
    while (std::getline(in, line)) {
        const std::string head = "### Channel `";
        if (line.rfind(head, 0) == 0) {
            channel = line.substr(head.size(), line.find('`', head.size()) - head.size());
            out[channel];
        } else if (line.rfind("#", 0) == 0) {
            channel.clear();
        } else if (!channel.empty() && line.rfind("| `", 0) == 0) {
            out[channel].push_back(cells(line));
        }
    }
    return out;
}

}  // namespace

static void every_published_field_has_its_row_in_order(void**) {
    const auto tables = doc_tables("docs/teleopd.md");
    assert_false(tables.empty());
    std::map<std::string, std::size_t> next;
    int wrong = 0;
    for (const app::FieldDoc& d : app::field_docs()) {
        auto t = tables.find(d.channel);
        if (t == tables.end()) {
            std::printf("docs/teleopd.md has no \"### Channel `%s`\" table\n", d.channel.c_str());
            ++wrong;
            continue;
        }
        const std::size_t i = next[d.channel]++;
        const std::vector<std::string> want = cells(row_of(d));
        if (i >= t->second.size() || t->second[i] != want) {
            std::printf("docs/teleopd.md, channel %s, row %zu should be:\n%s\n", d.channel.c_str(), i + 1,
                        row_of(d).c_str());
            ++wrong;
        }
    }
    for (const auto& [channel, rows] : tables)
        if (rows.size() != next[channel]) {
            std::printf("docs/teleopd.md, channel %s: %zu rows, the record publishes %zu fields\n", channel.c_str(),
                        rows.size(), next[channel]);
            ++wrong;
        }
    assert_int_equal(wrong, 0);
}

static void the_schemas_publish_what_the_docs_list(void**) {
    std::map<std::string, std::vector<std::string>> docs;
    for (const app::FieldDoc& d : app::field_docs()) docs[d.channel].push_back(d.field + " " + d.unit);
    for (const ipc::Schema& s : {app::slave_schema(), app::master_schema()}) {
        assert_false(s.validate().has_value());
        for (const ipc::ChannelSpec& ch : s.channels()) {
            std::vector<std::string> got;
            for (const ipc::FieldSpec& f : ch.fields) got.push_back(f.name + " " + f.unit);
            assert_true(got == docs[ch.name]);
        }
    }
}

// The layouts every telemetry reader that copies a record (tests, tools) was built against.
static void the_layouts_stay(void**) {
    assert_int_equal(sizeof(app::SlaveSample), 200);  // ground truth (object, true_tau) is the world channel's
    assert_int_equal(offsetof(app::SlaveSample, q1), 16);
    assert_int_equal(offsetof(app::SlaveSample, guard_rejected), 160);
    assert_int_equal(sizeof(app::MasterSample), 136);
    assert_int_equal(offsetof(app::MasterSample, grip_x), 16);
    assert_int_equal(sizeof(app::LinkSample), 120);  // + session_id (issue 13: recordings line up)
    assert_int_equal(offsetof(app::LinkSample, success_rate), 16);
    assert_int_equal(sizeof(app::LoopsSample), 136);
    assert_int_equal(offsetof(app::LoopsSample, overruns), 104);
    const ipc::Schema s = app::slave_schema();
    const ipc::FieldSpec* f = s.channels()[2].find("overruns_3");
    assert_non_null(f);
    assert_int_equal(f->offset, offsetof(app::LoopsSample, overruns) + 3 * sizeof(std::uint64_t));
    assert_int_equal(static_cast<int>(f->type), static_cast<int>(ipc::FieldType::u64));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(every_published_field_has_its_row_in_order),
        cmocka_unit_test(the_schemas_publish_what_the_docs_list),
        cmocka_unit_test(the_layouts_stay),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
