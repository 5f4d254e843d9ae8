// The telemetry field tables in docs/ are kept in step with the records' one declaration (the
// product's in rt/app/telemetry_records.hpp, the command channel's in ipc/command_layout.hpp, the
// world's in rt/world/world_telemetry.hpp): each channel's table lists exactly its published
// fields, in layout order, each with its unit and meaning; and the schemas teleopd writes carry the
// same fields, each at its member's offset inside a struct of the layout telemetry readers know.
#include <cstddef>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "ipc/command_drain.hpp"
#include "rt/app/telemetry.hpp"
#include "rt/world/world_telemetry.hpp"
// cmocka.h defines fail() as a macro: include it after the standard headers.
#include "tests/support/md_table.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;

namespace {

using teleop::test::cells;

// Where the tables live: the product's and the world's channels in docs/teleopd.md, the command
// channel's in docs/commands.md beside the command segment it acknowledges.
constexpr const char* kDocs[] = {"docs/teleopd.md", "docs/commands.md"};

std::vector<ipc::FieldDoc> all_field_docs() {
    std::vector<ipc::FieldDoc> out = app::field_docs();
    for (const auto& more : {ipc::command_field_docs(), world::world_field_docs()})
        out.insert(out.end(), more.begin(), more.end());
    return out;
}

// Every channel a box can publish: the product's, the command acknowledgements, the world's.
std::vector<ipc::Schema> all_schemas() {
    std::vector<ipc::Schema> out{app::slave_schema(), app::master_schema()};
    for (ipc::Schema& s : out) ipc::add_command_channel(s);
    world::add_world_channel(out[0]);
    return out;
}

std::string row_of(const ipc::FieldDoc& d) {
    return "| `" + d.field + "` | " + (d.unit.empty() ? "" : d.unit + " ") + "| " + d.meaning + " |";
}

struct Table {
    std::string file;
    std::vector<std::vector<std::string>> rows;
};
using Tables = std::map<std::string, Table>;

// Channel -> its table's rows (cells), read under the headings "### Channel `NAME`".
Tables doc_tables() {
    Tables out;
    for (const char* path : kDocs) {
        std::ifstream in(path);
        if (!in) fail_msg("cannot read %s", path);
        std::string line, channel;
        while (std::getline(in, line)) {
            const std::string head = "### Channel `";
            if (line.rfind(head, 0) == 0) {
                channel = line.substr(head.size(), line.find('`', head.size()) - head.size());
                if (out.count(channel) != 0) fail_msg("%s: a second table for channel %s", path, channel.c_str());
                out[channel].file = path;
            } else if (line.rfind("#", 0) == 0) {
                channel.clear();
            } else if (!channel.empty() && line.rfind("| `", 0) == 0) {
                out[channel].rows.push_back(cells(line));
            }
        }
    }
    return out;
}

}  // namespace

static void every_published_field_has_its_row_in_order(void**) {
    const Tables tables = doc_tables();
    std::map<std::string, std::size_t> next;
    int wrong = 0;
    for (const ipc::FieldDoc& d : all_field_docs()) {
        auto t = tables.find(d.channel);
        if (t == tables.end()) {
            if (next[d.channel]++ == 0) std::printf("docs/ has no \"### Channel `%s`\" table\n", d.channel.c_str());
            ++wrong;
            continue;
        }
        const std::size_t i = next[d.channel]++;
        const std::vector<std::string> want = cells(row_of(d));
        if (i >= t->second.rows.size() || t->second.rows[i] != want) {
            std::printf("%s, channel %s, row %zu should be:\n%s\n", t->second.file.c_str(), d.channel.c_str(), i + 1,
                        row_of(d).c_str());
            ++wrong;
        }
    }
    for (const auto& [channel, table] : tables)
        if (table.rows.size() != next[channel]) {
            std::printf("%s, channel %s: %zu rows, the record publishes %zu fields\n", table.file.c_str(),
                        channel.c_str(), table.rows.size(), next[channel]);
            ++wrong;
        }
    assert_int_equal(wrong, 0);
}

static void the_schemas_publish_what_the_docs_list(void**) {
    std::map<std::string, std::vector<std::string>> docs;
    for (const ipc::FieldDoc& d : all_field_docs()) docs[d.channel].push_back(d.field + " " + d.unit);
    std::size_t channels = 0;
    for (const ipc::Schema& s : all_schemas()) {
        assert_false(s.validate().has_value());
        for (const ipc::ChannelSpec& ch : s.channels()) {
            std::vector<std::string> got;
            for (const ipc::FieldSpec& f : ch.fields) got.push_back(f.name + " " + f.unit);
            if (got != docs[ch.name]) fail_msg("channel %s: the schema's fields are not the declaration's", ch.name.c_str());
            ++channels;
        }
    }
    assert_int_equal(channels, 5 + 5 + 1);  // slave, link, loops, latency, command, world; master, link, loops, latency, command
}

// The layouts every telemetry reader that copies a record (tests, tools) was built against.
static void the_layouts_stay(void**) {
    assert_int_equal(sizeof(app::SlaveSample), 312);  // + cmd_seq, cmd_epoch (issue 14), strain_stuck1..3, position_jumps1..3, _spread (issue 15); + stale_hand .. io_setpoints_missed (issue 16); ground truth is the world channel's
    assert_int_equal(offsetof(app::SlaveSample, q1), 16);
    assert_int_equal(offsetof(app::SlaveSample, guard_rejected), 160);
    assert_int_equal(sizeof(app::MasterSample), 272);  // + slave_q1..slave_q_spread, buttons, variable_mapping (issue 12); + lineage_*, stale_grip .. io_force_timeouts (issue 16)
    assert_int_equal(offsetof(app::MasterSample, grip_x), 16);
    assert_int_equal(sizeof(app::LinkSample), 136);  // + session_id (issue 13), rtt_p50_us, peer_offset_us (issue 16)
    assert_int_equal(offsetof(app::LinkSample, success_rate), 16);
    assert_int_equal(sizeof(app::LoopsSample), 136);
    assert_int_equal(offsetof(app::LoopsSample, overruns), 104);
    assert_int_equal(sizeof(app::LatencySample), 280);  // issue 12: every wake-up, binned
    assert_int_equal(offsetof(app::LatencySample, n), 24);
    assert_int_equal(sizeof(ipc::command::CommandAck), 80);
    assert_int_equal(offsetof(ipc::command::CommandAck, value), 24);
    assert_int_equal(sizeof(world::WorldSample), 64);
    assert_int_equal(offsetof(world::WorldSample, true_tau1), 16);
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
