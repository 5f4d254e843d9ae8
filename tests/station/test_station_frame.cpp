// The station's core (the tools/station library) in-process, without HTTP: what a box of another
// build may publish reaches the frame as data, never as undefined behaviour, and an answer that
// echoes bytes which are not UTF-8 is still written. Both found by fuzz_station (regression inputs
// in tests/fuzz/corpus/fuzz_station/); each case fails on the code before the fix.
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <string>

#include "ipc/telemetry_writer.hpp"
#include "tests/station/fake_master.hpp"
#include "tests/system/sys_files.hpp"
#include "tools/station/station.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using nlohmann::json;
using teleop::ipc::FieldType;

namespace {

// A master whose every field is f64 (fields are read by name, whatever their type).
struct OtherBuildMaster : station_test::FakeMasterSegment {
    static constexpr const char* kFields[] = {"contact", "selected", "precontact", "abort", "buttons", "f1"};
    bool open(const std::string& name) {
        teleop::ipc::Schema schema;
        auto& ch = schema.channel("master", 1000.0, 64).field("t_ns", FieldType::i64, "ns");
        for (const char* f : kFields) ch.field(f, FieldType::f64, "");
        return create(name, schema);
    }
    void write(std::int64_t t, double contact, double selected, double precontact, double abort, double buttons) {
        const double v[6] = {contact, selected, precontact, abort, buttons, 1.5};
        unsigned char sample[56];
        std::memcpy(sample, &t, 8);
        std::memcpy(sample + 8, v, sizeof v);
        w.write(sample);
    }
};

teleop::station::Station make_station(const std::string& master, bool buttons) {
    teleop::station::StationOptions o;
    o.master = master, o.slave = "";
    o.sessions_dir = "/tmp/teleop-station-frame-" + std::to_string(getpid());
    o.answers_from_buttons = buttons;
    teleop::station::Assets assets;
    std::string why;
    if (!assets.load(sys_test::repo_root() + "/tools/teleop-station/www", &why)) fail_msg("assets: %s", why.c_str());
    return teleop::station::Station(o, std::move(assets));
}

json get(teleop::station::Station& st, const std::string& path, unsigned* status = nullptr) {
    json j;
    st.handle("GET", path, "", [&](teleop::station::Answer a) {
        if (status) *status = a.status;
        j = json::parse(a.body, nullptr, false);
    });
    return j;
}

}  // namespace

// NaN, -1 and 1e300 in the fields the frame turns into bits and names: null (as for a field the
// box does not have), and a buttons field of -1 is no press of every button. Before: a cast of
// each (undefined behaviour; UBSan stops there), -1 shown as all three fingers in contact, NaN as
// none, the pre-contact named "?", and -1 counted as a press of all buttons at once.
static void nonsense_in_integer_fields_is_no_value(void**) {
    const std::string name = "st-frame-" + std::to_string(getpid());
    OtherBuildMaster m;
    assert_true(m.open(name));
    teleop::station::Station st = make_station(name, true);
    m.write(1, 0, 0, 0, 0, 0);
    st.tick(1.0);  // opens the segment, learns that nothing is held
    st.tick(1.1);
    m.write(2, NAN, -1.0, NAN, 1e300, -1.0);
    st.tick(1.2);
    const json f = get(st, "/api/state");
    assert_false(f.is_discarded());
    const json& mj = f["master"];
    assert_true(mj["live"].get<bool>());
    assert_true(mj["f"][0] == json(1.5) && mj["contact"].is_null());
    assert_true(mj["selected"].is_null());
    assert_true(mj["precontact"].is_null());
    assert_true(mj["abort"].is_null());
    m.write(3, 1, 5, 2, 0, 0);  // sane again: shown
    st.tick(1.3);
    const json g = get(st, "/api/state")["master"];
    assert_true(g["contact"] == json::array({true, false, false}));
    assert_true(g["selected"] == json::array({true, false, true}));
    assert_string_equal(g["precontact"].get<std::string>().c_str(), "contact");
    assert_int_equal(get(st, "/api/stats")["button_presses_ignored"].get<int>(), 0);
}

// A path of bytes that are not UTF-8, echoed in the 404 and the 405: answered with U+FFFD in
// their place. Before: nlohmann's dump() threw, out of Station::handle (the station ended).
static void an_answer_echoing_bytes_that_are_not_utf8_is_written(void**) {
    teleop::station::Station st = make_station("", false);
    unsigned status = 0;
    json j = get(st, "/\x80\xff", &status);
    assert_int_equal(status, 404);
    assert_true(j.is_object() && j["error"].is_string());
    assert_non_null(std::strstr(j["error"].get<std::string>().c_str(), "no such page: /\xef\xbf\xbd"));
    st.handle("PUT", "/\xc3", "", [&](teleop::station::Answer a) { status = a.status, j = json::parse(a.body, nullptr, false); });
    assert_int_equal(status, 405);
    assert_true(j.is_object());
}

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test(nonsense_in_integer_fields_is_no_value),
        cmocka_unit_test(an_answer_echoing_bytes_that_are_not_utf8_is_written),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
