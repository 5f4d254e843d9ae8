// The station's pages in a real browser: a running emulated rig (teleopd pair on loopback, the
// scripted Exp. 2 operator on the master as the participant only: the station sets the mapping),
// teleop-station in front of it, and headless Chromium
// driven by tests/station/browser_check.py. The script reports what the page shows; this suite
// judges it against the master's telemetry, recorded here while the browser runs: every force the
// bars show is the telemetry's sample it names, drawn to scale within a pixel, and recent; the 2 N
// and 7 N marks sit where those forces would; hiding the hand hides it; the command buttons change
// the box's state (seen in its telemetry); the experimenter's session leaves its files.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include <sys/stat.h>

#include "tests/station/station_rig.hpp"
#include "tests/station/client_record.hpp"
#include "tools/experiment/session_record.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace station_test;
using nlohmann::json;

namespace {

constexpr double kFramePeriodMs = 1000.0 / 30.0;  // the station's default rate

}  // namespace

static void the_pages_show_the_rig_and_drive_it(void**) {
    Scratch s;
    const std::string tag = std::to_string(getpid());
    // The scripted operator's run is short (about 100 s): the master starts once the browser is up.
    Rig rig = start_rig(s, tag, "operator = \"participant\"\ntrials = 16",
                        "objects = [\"plush-doll\", \"ocean-ball\", \"tennis-ball\", \"toy-egg\"]", {}, false);
    if (rig.http_port < 0) fail_msg("%s", rig.why.c_str());
    const json cfg = json_of(http(rig.http_port, "GET", "/api/config"));
    const double full = cfg["force_full_scale_n"];

    // Screenshots under build/ (make station-shots points STATION_SHOTS at docs/station/).
    const char* env_shots = std::getenv("STATION_SHOTS");
    const std::string shots = env_shots && *env_shots ? env_shots : sys_test::repo_root() + "/build/station-shots";
    const std::string ready = s.dir + "/browser.ready";
    mkdir((sys_test::repo_root() + "/build").c_str(), 0755);
    mkdir(shots.c_str(), 0755);
    std::string err;
    Child browser = start(s, "browser", {"/usr/bin/python3", sys_test::repo_root() + "/tests/station/browser_check.py", "--url",
                                         "http://127.0.0.1:" + std::to_string(rig.http_port), "--shots", shots, "--out", s.dir + "/result.json",
                                         "--ready", ready},
                          &err);
    if (browser.pid < 0) fail_msg("%s", err.c_str());
    struct stat st{};
    if (!teleop::test::wait_until([&] { return stat(ready.c_str(), &st) == 0 || teleop::tools::wait_for(browser, 0); }, 300) || stat(ready.c_str(), &st) != 0)
        fail_msg("the browser did not come up:\n%s", s.read("browser.log").c_str());
    if (!start_master(s, rig)) fail_msg("%s", rig.why.c_str());
    ForceRecord rec;
    const bool done = record_while(rig.seg_m, browser, 400, rec);
    std::printf("%s\n", s.read("browser.log").substr(0, 3000).c_str());
    if (!done) fail_msg("browser_check.py did not finish within 400 s");
    const json r = json::parse(read_text(s.dir + "/result.json"), nullptr, false);
    if (r.is_discarded() || r.contains("error") || browser.status != 0)
        fail_msg("browser_check.py failed (exit %d): %s", browser.status, r.is_discarded() ? "no result" : r.value("error", "?").c_str());

    // The bars: each shows the sample it names, to scale; the marks at 2 N and 7 N.
    std::vector<double> staleness_ms;
    int nonzero = 0;
    for (const json& reading : r["readings"]) {
        const std::int64_t before = reading["before_ns"], after = reading["after_ns"];
        int i = 0;
        for (const char* k : {"f1", "f2", "f3", "fm"}) {
            const json& b = reading["bars"][k];
            const std::int64_t t = std::stoll(b["t_ns"].get<std::string>());
            const auto it = rec.find(t);
            if (it == rec.end()) fail_msg("bar %s names sample t_ns %lld, which the master never published", k, static_cast<long long>(t));
            const double want = it->second[static_cast<std::size_t>(i++)], shown = b["value"];
            if (shown != want) fail_msg("bar %s shows %.9g N, the telemetry's sample %lld has %.9g N", k, shown, static_cast<long long>(t), want);
            const double px = 1.0 / b["height_px"].get<double>();  // one pixel, as a fraction of the bar
            const double drawn = b["frac"].get<double>(), scaled = std::clamp(want / full, 0.0, 1.0);
            if (std::fabs(drawn - scaled) > px + 1e-9) fail_msg("bar %s drawn at %.4f of its height, %.3f N is %.4f", k, drawn, want, scaled);
            for (const double n : {2.0, 7.0}) {
                const double at = b["marks"][std::to_string(static_cast<int>(n))].get<double>() * full;
                if (std::fabs(at - n) > full * px) fail_msg("bar %s: the %g N mark is drawn at %.3f N", k, n, at);
            }
            if (t > after) fail_msg("bar %s shows a sample from after the reading", k);
            if (std::fabs(want) > 0.5) ++nonzero;
        }
        staleness_ms.push_back(std::max<double>(0.0, static_cast<double>(before - std::stoll(reading["bars"]["f1"]["t_ns"].get<std::string>())) * 1e-6));
    }
    assert_true(staleness_ms.size() >= 10);
    assert_true(nonzero > 0);  // the operator squeezed while we looked: not a page of zeros
    std::sort(staleness_ms.begin(), staleness_ms.end());
    const double best = staleness_ms.front(), median = staleness_ms[staleness_ms.size() / 2];
    std::printf("bar staleness at reading start: best %.1f ms, median %.1f ms, worst %.1f ms (frame %.1f ms)\n", best,
                median, staleness_ms.back(), kFramePeriodMs);
    // One frame, plus what a loaded shared machine adds to a browser's round trip.
    if (best > kFramePeriodMs + 15.0) fail_msg("no reading showed a sample within one frame (%.1f ms) of its time: best %.1f ms", kFramePeriodMs, best);

    // The hand toggles; the commands changed the box.
    assert_false(r["hand_hidden"]["hand_displayed"].get<bool>());
    assert_true(r["hand_hidden"]["note_displayed"].get<bool>());
    assert_true(r["hand_shown_again"].get<bool>());
    assert_int_equal(r["mapping_constant"]["status"].get<int>(), 200);
    assert_int_equal(r["kp_440"]["status"].get<int>(), 200);
    assert_int_equal(r["kp_refused"]["status"].get<int>(), 409);
    assert_non_null(strstr(r["kp_refused"]["text"].get<std::string>().c_str(), "refused: wrong state"));
    assert_non_null(strstr(r["hand_source"].get<std::string>().c_str(), "measured"));

    // The Exp. 2 session the two pages clicked through: every answer recorded, in the order given,
    // as the procedure presented it; the training object was named and pictured.
    const json& ses = r["session"];
    assert_true(ses["done"].get<bool>());
    assert_true(ses["shown"].size() >= 2);
    for (const json& sh : ses["shown"]) {
        assert_true(sh["img_loaded"].get<bool>());
        assert_non_null(strstr(sh["img"].get<std::string>().c_str(), ("object-" + sh["object"].get<std::string>() + ".svg").c_str()));
    }
    const std::string dir = s.dir + "/sessions/browser-test-exp2-seed7";
    const std::string csv = read_text(dir + "/" + teleop::experiment::kTrialsFile);
    assert_true(csv.rfind(teleop::experiment::csv_header(), 0) == 0);
    std::istringstream lines(csv.substr(teleop::experiment::csv_header().size()));
    std::vector<teleop::experiment::TrialRecord> rows;
    for (std::string line; std::getline(lines, line);) {
        teleop::experiment::TrialRecord t;
        std::string why;
        if (!teleop::experiment::parse_row(line, t, &why)) fail_msg("trials.csv row %zu: %s", rows.size() + 1, why.c_str());
        rows.push_back(t);
    }
    const json& answers = ses["answers"];
    assert_int_equal(rows.size(), answers.size());
    int identification = 0, tests = 0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const auto& t = rows[i];
        const json& a = answers[i];
        assert_int_equal(t.trial, i + 1);
        assert_string_equal(t.phase.c_str(), a["phase"].get<std::string>().c_str());
        assert_string_equal(t.object.c_str(), a["object"].get<std::string>().c_str());
        assert_string_equal(t.answer.c_str(), a["answer"].get<std::string>().c_str());
        assert_int_equal(t.correct, t.object == t.answer ? 1 : 0);
        assert_string_equal(t.mapping.c_str(), "constant");
        assert_int_equal(t.block, 1);
        assert_string_equal(t.source.c_str(), "station");
        assert_true(t.t_start_unix_ns > 0 && t.t_start_unix_ns <= t.t_end_unix_ns);
        assert_true(a["picture_hidden"].get<bool>());  // no picture in a test or identification trial
        if (t.phase == "identification") {
            ++identification;
            assert_int_equal(a["choices"].size(), 4);  // the four, in the screen's order of stiffness
            assert_string_equal(a["choices"][0].get<std::string>().c_str(), "plush-doll");
            assert_string_equal(a["choices"][3].get<std::string>().c_str(), "toy-egg");
        } else {
            assert_string_equal(t.phase.c_str(), "training-test");
            ++tests;
            assert_int_equal(a["choices"].size(), 2);
        }
    }
    assert_int_equal(identification, 5);
    assert_true(tests >= 1);
    assert_int_equal(rows.back().phase == "identification" ? 1 : 0, 1);
    const json side = json::parse(read_text(dir + "/" + teleop::experiment::kSidecarFile), nullptr, false);
    assert_false(side.is_discarded());
    assert_string_equal(side["participant"].get<std::string>().c_str(), "browser-test");
    assert_int_equal(side["seed"].get<int>(), 7);
    assert_string_equal(side["git_revision"].get<std::string>().c_str(), "test-revision");
    assert_true(side["config_hash"].get<std::string>().rfind("sha256:", 0) == 0);
    assert_true(side["end_unix_ns"].is_number());
    assert_true(side["start_unix_ns"].get<std::int64_t>() <= side["end_unix_ns"].get<std::int64_t>());
    assert_int_equal(side["trials"].get<int>(), static_cast<int>(rows.size()));
    // the station set the rig for each presentation: the object placed, the mapping and k_p once
    int objects = 0, mapping = 0, kp = 0, acks = 0;
    for (const json& e : side["events"]) {
        if (e["event"] == "command") {
            const std::string text = e["text"];
            objects += text.rfind("object ", 0) == 0;
            mapping += text == "mapping constant";
            kp += text == "kp 400";
        }
        acks += e["event"] == "ack";
    }
    assert_int_equal(objects, static_cast<int>(2 * tests + rows.size()));  // two labelled presentations per round
    assert_int_equal(mapping, 1);
    assert_int_equal(kp, 1);
    assert_true(acks >= objects);
}

static void the_commands_reached_the_box(void**) {
    // A fresh pair for the box side of the commands: the page's clicks as the box sees them.
    Scratch s;
    Rig rig = start_rig(s, std::to_string(getpid()) + "b", "seed = 1", "objects = [\"ocean-ball\"]");
    if (rig.http_port < 0) fail_msg("%s", rig.why.c_str());
    assert_true(master_shows(rig.seg_m, [](auto v) { return v("link_up") == 1.0; }));
    HttpReply a = http(rig.http_port, "POST", "/api/command", R"({"command":"mapping","value":"constant"})");
    assert_int_equal(a.status, 200);
    a = http(rig.http_port, "POST", "/api/command", R"({"command":"kp","value":440})");
    assert_int_equal(a.status, 200);
    assert_true(master_shows(rig.seg_m, [](auto v) { return std::fabs(v("k_p_deg_per_m") - 440.0) < 1e-6; }));
    a = http(rig.http_port, "POST", "/api/command", R"({"command":"object","value":"tennis-ball"})");
    assert_int_equal(a.status, 200);
    assert_int_equal(json_of(a)["next_object"].get<int>(), 3);  // the world's third object
}

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test_teardown(the_pages_show_the_rig_and_drive_it, stop_all),
        cmocka_unit_test_teardown(the_commands_reached_the_box, stop_all),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
