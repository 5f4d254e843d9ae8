// The station leading the rig (issue 12): Exp. 1's answers from the Falcon's grip buttons (a
// press in the master's `buttons` telemetry recorded as the answer), and the emulated rig running
// the mapping the station commands (the scripted operator as the participant only, never setting
// the mapping itself).
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "ipc/telemetry_writer.hpp"
#include "tests/station/fake_master.hpp"
#include "tests/station/station_rig.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace station_test;
using nlohmann::json;

namespace {

// A session's trials.csv as rows of column -> value.
std::vector<std::map<std::string, std::string>> read_trials(const std::string& path) {
    std::ifstream in(path);
    std::string line;
    std::vector<std::string> head;
    std::vector<std::map<std::string, std::string>> rows;
    const auto split = [](const std::string& l) {
        std::vector<std::string> f;
        std::stringstream ss(l);
        std::string x;
        while (std::getline(ss, x, ',')) f.push_back(x);
        if (!l.empty() && l.back() == ',') f.emplace_back();
        return f;
    };
    if (std::getline(in, line)) head = split(line);
    while (std::getline(in, line)) {
        const auto f = split(line);
        std::map<std::string, std::string> r;
        for (std::size_t i = 0; i < head.size() && i < f.size(); ++i) r[head[i]] = f[i];
        rows.push_back(r);
    }
    return rows;
}

json get(int port, const char* path) { return json_of(http(port, "GET", path)); }

// A master's telemetry written by the test itself: the fields the station reads for the buttons.
struct FakeMaster : station_test::FakeMasterSegment {
    std::int64_t t = 0;
    bool open(const std::string& name) {
        teleop::ipc::Schema schema;
        schema.channel("master", 1000.0, 256)
            .field("t_ns", teleop::ipc::FieldType::i64, "ns")
            .field("buttons", teleop::ipc::FieldType::u8, "");
        return create(name, schema);
    }
    void write(std::uint8_t buttons) {
        std::byte sample[64]{};
        t += 1000000;
        std::memcpy(sample, &t, sizeof t);
        std::memcpy(sample + 8, &buttons, 1);
        w.write(sample);
    }
};

}  // namespace

// `--answers buttons`: a press of grip button 2 while the comparison asks for an answer is recorded
// as "second"; a press while nothing is asked is ignored and counted; the page's answer is refused
// (one source of answers, named). Fails on the old station (no --answers, no `buttons` field).
static void a_grip_button_press_is_the_answer(void**) {
    Scratch s;
    const std::string seg = "st-btn-" + std::to_string(getpid());
    FakeMaster m;
    assert_true(m.open(seg));
    m.write(0);
    Rig rig;
    start_station(s, {"--master", seg, "--slave", "-", "--answers", "buttons", "--answer-buttons", "1,2"}, rig);
    if (rig.http_port < 0) fail_msg("%s", rig.why.c_str());
    const int port = rig.http_port;
    // the station has drained a sample with nothing held (its first drain only learns the state)
    const auto seen = [&](double buttons) {
        return teleop::test::wait_until([&] {
            m.write(static_cast<std::uint8_t>(buttons));
            const json f = get(port, "/api/state");
            return !f.is_discarded() && f["master"].value("buttons", json()) == json(buttons);
        }, 20);
    };
    assert_true(seen(0));
    assert_true(seen(0));  // a second frame: the state known before the presses below
    HttpReply a = http(port, "POST", "/api/session/start", R"({"participant":"B1","experiment":"exp1","seed":3,"object":"ocean-ball"})");
    assert_int_equal(a.status, 200);
    assert_int_equal(json_of(a)["procedure"]["presentation"]["interval"].get<int>(), 1);
    // a press during the first interval asks nothing: ignored, counted
    m.write(2), m.write(0);
    assert_true(teleop::test::wait_until([&] { return get(port, "/api/stats").value("button_presses_ignored", 0) >= 1; }, 20));
    assert_int_equal(http(port, "POST", "/api/session/next", "{}").status, 200);
    const json pr = get(port, "/api/session")["procedure"]["presentation"];
    assert_int_equal(pr["interval"].get<int>(), 2);
    a = http(port, "POST", "/api/session/answer", R"({"answer":"first"})");
    assert_int_equal(a.status, 409);
    assert_non_null(std::strstr(a.body.c_str(), "grip buttons"));
    m.write(2), m.write(2), m.write(0);  // button 2 pressed, held two ticks, let go: one press
    assert_true(teleop::test::wait_until([&] { return get(port, "/api/session").value("trials", 0) == 1; }, 20));
    assert_int_equal(get(port, "/api/stats")["button_answers"].get<int>(), 1);
    const auto rows = read_trials(s.dir + "/sessions/B1-exp1-seed3/trials.csv");
    assert_int_equal(rows.size(), 1);
    assert_string_equal(rows[0].at("answer").c_str(), "second");
    assert_string_equal(rows[0].at("phase").c_str(), "staircase");
    assert_string_equal(rows[0].at("source").c_str(), "station");
    assert_int_equal(http(port, "POST", "/api/session/end", "{}").status, 200);
    stop_all(nullptr);
}

// The emulated rig led by the station: the scripted operator (emulation.operator = "participant")
// grasps, the station sets the mapping. Across several of the operator's grasps (a trial's start
// among them) the master runs the mapping the station commanded and the session records: constant.
// With the old rig the operator commanded `mapping variable` at each of its trials.
static void the_rig_runs_the_mapping_the_station_records(void**) {
    Scratch s;
    const std::string tag = std::to_string(getpid()) + "m";
    Rig rig = start_rig(s, tag, "operator = \"participant\"\ntrials = 16", R"(objects = ["ocean-ball", "tennis-ball"])");
    if (rig.http_port < 0) fail_msg("%s", rig.why.c_str());
    const int port = rig.http_port;
    assert_int_equal(http(port, "POST", "/api/session/start", R"({"participant":"M1","experiment":"exp2","seed":7,"mapping_order":["constant"]})").status, 200);
    // the station's `mapping constant` accepted
    json rig_cmds;
    const bool accepted = teleop::test::wait_until([&] {
        rig_cmds = get(port, "/api/session")["procedure"]["rig"];
        for (const json& c : rig_cmds)
            if (c["command"].value("command", "") == "mapping") return c["status"] == json(200);
        return false;
    }, 20);
    if (!accepted) fail_msg("the station's mapping command: %s", rig_cmds.dump().c_str());
    // the master's newest sample, polled from here over four grasps (a constant trial has three: one of the
    // operator's trials begins among them), runs the constant mapping
    int grasps = 0, variable_samples = 0;
    bool touching = false;
    const bool watched = master_shows(rig.seg_m, [&](auto field) {
        if (field("variable_mapping") != 0) ++variable_samples;
        const bool c = field("contact") != 0;
        if (c && !touching) ++grasps;
        touching = c;
        return grasps >= 4 && !c;
    }, 120);
    std::printf("grasps watched: %d, samples under the variable mapping: %d\n", grasps, variable_samples);
    assert_true(watched);
    assert_int_equal(variable_samples, 0);
    // the participant's training: each object presented (five grasps), then the test trial answered
    json p;
    for (int i = 0; i < 2; ++i) assert_int_equal(http(port, "POST", "/api/session/next", "{}").status, 200);
    p = get(port, "/api/session")["procedure"]["presentation"];
    assert_string_equal(p["phase"].get<std::string>().c_str(), "training-test");
    assert_int_equal(http(port, "POST", "/api/session/answer", json({{"answer", p["object"]}}).dump()).status, 200);
    const auto rows = read_trials(s.dir + "/sessions/M1-exp2-seed7/trials.csv");
    assert_int_equal(rows.size(), 1);
    assert_string_equal(rows[0].at("mapping").c_str(), "constant");
    assert_true(master_shows(rig.seg_m, [&](auto field) { return field("variable_mapping") == 0; }, 5));
    assert_string_equal(get(port, "/api/state")["mapping"].get<std::string>().c_str(), "constant");
    assert_int_equal(http(port, "POST", "/api/session/end", "{}").status, 200);
    stop_all(nullptr);
}

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test_teardown(a_grip_button_press_is_the_answer, stop_all),
        cmocka_unit_test_teardown(the_rig_runs_the_mapping_the_station_records, stop_all),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
