// Bad input to teleop-station, from outside (plain sockets): unknown routes, wrong methods,
// malformed HTTP, JSON and WebSocket frames, commands the box refuses, a client that stops
// reading, 50 clients at once. The station answers each with a specific error, keeps serving the
// others, never blocks (frames keep coming) and loses no recorded trial. Its box is a master
// teleopd alone (link down), which is enough to be refused "wrong state".
#include <sched.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>

#include "tests/station/station_rig.hpp"
#include "tools/experiment/session_record.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace station_test;
using nlohmann::json;

namespace {

struct Fixture {
    Scratch s;
    Rig rig;
};
Fixture* g_fix = nullptr;

int setup(void**) {
    g_fix = new Fixture;
    g_fix->rig = start_rig(g_fix->s, std::to_string(getpid()), "seed = 1", nullptr, {"--rate", "120"});
    if (g_fix->rig.http_port < 0) {
        std::fprintf(stderr, "%s\n", g_fix->rig.why.c_str());
        return -1;
    }
    return 0;
}
int teardown(void** st) {
    stop_all(st);
    delete g_fix;
    return 0;
}
int port() { return g_fix->rig.http_port; }

json stats() { return json_of(http(port(), "GET", "/api/stats")); }

void expect_error(const HttpReply& r, int status, const char* text) {
    const json j = json_of(r);
    if (r.status != status || j.is_discarded() || !j.contains("error") || j["error"].get<std::string>().find(text) == std::string::npos)
        fail_msg("wanted %d with an error naming \"%s\", got %d: %s", status, text, r.status, r.body.c_str());
}

// A frame arrives on a fresh client: the station is serving.
bool serving() {
    Ws w;
    if (!w.open(port())) return false;
    const json f = w.next_json();
    return !f.is_discarded() && f["type"] == "frame";
}

}  // namespace

static void unknown_routes_and_methods(void**) {
    expect_error(http(port(), "GET", "/nope"), 404, "no such page: /nope");
    expect_error(http(port(), "GET", "/../../etc/passwd"), 404, "no such page");
    expect_error(http(port(), "GET", "/api/command"), 405, "takes POST");
    expect_error(http(port(), "DELETE", "/api/state"), 405, "only GET");
    const HttpReply page = http(port(), "GET", "/");
    assert_int_equal(page.status, 200);
    assert_non_null(strstr(page.body.c_str(), "force"));
    const HttpReply ws404 = http(port(), "GET", "", "",
                                 "GET /other HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                                 "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n");
    expect_error(ws404, 404, "the station's is /ws");
}

// A path that is not UTF-8 (Beast's parser passes 0x80..0xFF in a target) echoed in the 404: the
// station answers it and goes on. Found by fuzz_station (regression_invalid_utf8_path.bin): before,
// nlohmann's dump() threw on it and the exception ended the station, for a page and for /ws.
static void a_path_that_is_not_utf8_is_answered(void**) {
    const HttpReply page = http(port(), "", "", "", "GET /\x80\xffzz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
    expect_error(page, 404, "no such page: /");
    const HttpReply ws = http(port(), "", "", "",
                              "GET /\xc3 HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                              "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n");
    expect_error(ws, 404, "the station's is /ws");
    assert_true(serving());
}

static void malformed_http_and_json(void**) {
    expect_error(http(port(), "", "", "", "GARBAGE\r\n\r\n"), 400, "bad HTTP request");
    expect_error(http(port(), "", "", "", "POST /api/command HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 999999\r\n\r\n{"), 413, "bad HTTP request");
    expect_error(http(port(), "", "", "", "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX: " + std::string(20000, 'a') + "\r\n\r\n"), 431, "bad HTTP request");
    expect_error(http(port(), "POST", "/api/command", "{not json"), 400, "malformed JSON");
    expect_error(http(port(), "POST", "/api/command", "[1,2]"), 400, "a command is a JSON object");
    expect_error(http(port(), "POST", "/api/command", R"({"command":"frobnicate"})"), 400, "unknown command 'frobnicate'");
    expect_error(http(port(), "POST", "/api/command", R"({"command":"kp","value":"fast"})"), 400, "kp needs \"value\": a number");
    expect_error(http(port(), "POST", "/api/command", R"({"command":"mapping","value":"sideways"})"), 400, "\"constant\" or \"variable\"");
    expect_error(http(port(), "POST", "/api/command", R"({"command":"stop"})"), 400, "stop is not offered");
    assert_true(stats()["http_errors"].get<int>() >= 8);
    assert_true(serving());
}

static void commands_in_the_wrong_state(void**) {
    // the link is down (no slave) and the mapping variable: the box refuses, the station says why
    HttpReply r = http(port(), "POST", "/api/command", R"({"command":"kp","value":440})");
    assert_int_equal(r.status, 409);
    json j = json_of(r);
    assert_string_equal(j["reason"].get<std::string>().c_str(), "refused: wrong state");
    assert_non_null(strstr(j["hint"].get<std::string>().c_str(), "constant mapping first"));
    r = http(port(), "POST", "/api/command", R"({"command":"precontact"})");
    assert_int_equal(r.status, 409);
    assert_string_equal(json_of(r)["reason"].get<std::string>().c_str(), "refused: wrong state");
    r = http(port(), "POST", "/api/command", R"({"command":"object","value":"tennis-ball","box":"master"})");
    assert_int_equal(r.status, 409);
    assert_string_equal(json_of(r)["reason"].get<std::string>().c_str(), "refused: not this box");
    expect_error(http(port(), "POST", "/api/command", R"({"command":"object","value":"tennis-ball"})"), 503, "slave box");
    assert_int_equal(http(port(), "POST", "/api/command", R"({"command":"mapping","value":"constant"})").status, 200);
    r = http(port(), "POST", "/api/command", R"({"command":"kp","value":1e6})");
    assert_int_equal(r.status, 409);
    assert_non_null(strstr(json_of(r)["hint"].get<std::string>().c_str(), "[100, 1200]"));
    assert_true(master_shows(g_fix->rig.seg_m, [](auto v) { return v("k_p_deg_per_m") == 400.0; }));  // nothing changed by refusals
}

// The next message that is not a telemetry frame, skipping at most 600 frames (20 s at 30 Hz):
// an answer that never comes fails the test instead of hanging it.
static json next_non_frame(Ws& a, const char* after) {
    json last;
    for (int i = 0; i < 600; ++i) {
        json m = a.next_json();
        if (m.is_discarded() || m["type"] != "frame") return m;
        last = std::move(m);
    }
    fail_msg("no answer to %s among 600 telemetry frames (the last: seq %s, station %s, last acks %s; stats %s)", after,
             last["seq"].dump().c_str(), last["station"].dump().c_str(), last["last_ack"].dump().c_str(),
             json_of(http(port(), "GET", "/api/stats")).dump().c_str());
    return json();
}

static void malformed_websocket_messages(void**) {
    Ws a;
    assert_true(a.open(port()));
    assert_true(a.send_text("{not json"));
    json m;
    m = next_non_frame(a, "{not json");
    assert_string_equal(m["type"].get<std::string>().c_str(), "error");
    assert_non_null(strstr(m["error"].get<std::string>().c_str(), "malformed JSON"));
    assert_true(a.send_text(R"({"type":"dance"})"));
    m = next_non_frame(a, "type dance");
    assert_non_null(strstr(m["error"].get<std::string>().c_str(), "unknown message type 'dance'"));
    assert_true(a.send_frame(0x82, "\x01\x02"));  // binary
    m = next_non_frame(a, "a binary message");
    assert_non_null(strstr(m["error"].get<std::string>().c_str(), "binary messages"));
    assert_true(a.send_text(R"({"type":"command","command":"kp","value":1e6})"));  // refused by the box, answered here
    m = next_non_frame(a, "kp 1e6");
    assert_string_equal(m["type"].get<std::string>().c_str(), "answer");
    assert_int_equal(m["status"].get<int>(), 409);

    // frames that break the protocol: unmasked, a reserved opcode, an oversized message
    const int before = stats()["ws_protocol_errors"];
    for (const auto& [first, payload, unmasked] : {std::tuple<int, std::string, bool>{0x81, "{}", true}, {0x83, "x", false},
                                                   {0x81, std::string(20000, 'x'), false}}) {
        Ws bad;
        assert_true(bad.open(port()));
        assert_true(bad.send_frame(static_cast<std::uint8_t>(first), payload, unmasked));
        for (int i = 0; i < 600 && !bad.closed && !bad.next_text(20).empty(); ++i) {}  // frames until the server closes (20 s of them at most)
        assert_true(bad.closed);
    }
    assert_true(teleop::test::wait_until([&] { return stats()["ws_protocol_errors"].get<int>() >= before + 3; }, 20));
    // the first client is still served
    m = a.next_json();
    assert_string_equal(m["type"].get<std::string>().c_str(), "frame");
}

static void a_client_that_stops_reading_blocks_nobody(void**) {
    Ws stuck, reader;
    assert_true(stuck.open(port(), 2048));  // a small window: its side fills up fast
    assert_true(reader.open(port()));
    const std::uint64_t dropped_before = stats()["frames_dropped"];
    std::uint64_t first = 0, last = 0;
    int got = 0;
    // the station keeps one frame for the stuck client and drops the rest; the reader sees every tick
    const bool dropped = teleop::test::wait_until([&] {
        const json f = reader.next_json(5);
        if (f.is_discarded() || f["type"] != "frame") return false;
        if (got++ == 0) first = f["seq"];
        last = f["seq"];
        return f["station"]["frames_dropped"].get<std::uint64_t>() > dropped_before + 50;
    }, 120);
    assert_true(dropped);
    std::printf("reader got %d frames of %llu ticks while the stuck client's were dropped\n", got,
                static_cast<unsigned long long>(last - first + 1));
    assert_true(static_cast<double>(got) >= 0.9 * static_cast<double>(last - first + 1));  // nothing held the reader back
    assert_true(serving());
    const HttpReply s = http(port(), "GET", "/api/state");
    assert_int_equal(s.status, 200);
}

static void fifty_clients_at_once(void**) {
    std::vector<std::unique_ptr<Ws>> clients;
    for (int i = 0; i < 50; ++i) {
        clients.push_back(std::make_unique<Ws>());
        if (!clients.back()->open(port())) fail_msg("client %d: no handshake", i);
    }
    std::uint64_t seen_clients = 0;
    for (int round = 0; round < 3; ++round)
        for (auto& c : clients) {
            const json f = c->next_json();
            if (f.is_discarded() || f["type"] != "frame") fail_msg("a client got no frame in round %d", round);
            seen_clients = std::max<std::uint64_t>(seen_clients, f["station"]["clients"].get<std::uint64_t>());
        }
    assert_true(seen_clients >= 50);
    assert_int_equal(http(port(), "GET", "/api/config").status, 200);
    clients.clear();
}

static void no_recorded_answer_is_lost(void**) {
    const std::string start = R"({"participant":"P9","experiment":"exp2","seed":3,"manual":true})";
    assert_int_equal(http(port(), "POST", "/api/session/start", start).status, 200);
    expect_error(http(port(), "POST", "/api/session/start", start), 409, "a session is open");
    assert_int_equal(http(port(), "POST", "/api/session/trial", R"({"phase":"identification","object":"toy-egg","answer":"toy-egg","correct":1})").status, 200);
    expect_error(http(port(), "POST", "/api/session/trial", "{torn"), 400, "malformed JSON");
    expect_error(http(port(), "POST", "/api/session/trial", R"({"colour":"red"})"), 400, "unknown column 'colour'");
    expect_error(http(port(), "POST", "/api/session/trial", R"({"object":"toy egg, broken"})"), 400, "column object");
    expect_error(http(port(), "POST", "/api/session/trial", R"({"trial":99})"), 400, "the station's to set");
    expect_error(http(port(), "POST", "/api/session/trial", R"({"block":"two"})"), 400, "column block: wrong type");
    assert_int_equal(http(port(), "POST", "/api/session/end", "{}").status, 200);
    expect_error(http(port(), "POST", "/api/session/trial", "{}"), 409, "no session is open");

    // a crash mid-trial leaves a torn row: resuming cuts it, names it, and numbering goes on
    const std::string dir = g_fix->s.dir + "/sessions/P9-exp2-seed3";
    std::ofstream(dir + "/trials.csv", std::ios::app) << "2,exp2,identif";
    const HttpReply resumed = http(port(), "POST", "/api/session/start", start);
    assert_int_equal(resumed.status, 200);
    assert_int_equal(json_of(resumed)["trials"].get<int>(), 1);
    const HttpReply t2 = http(port(), "POST", "/api/session/trial", R"({"phase":"identification","object":"plush-doll","answer":"ocean-ball","correct":0})");
    assert_int_equal(t2.status, 200);
    assert_int_equal(json_of(t2)["trial"].get<int>(), 2);
    assert_int_equal(http(port(), "POST", "/api/session/end", "{}").status, 200);
    std::ifstream in(dir + "/trials.csv");
    std::string line;
    std::vector<std::string> lines;
    while (std::getline(in, line)) lines.push_back(line);
    assert_int_equal(lines.size(), 3);
    for (std::size_t i = 1; i < lines.size(); ++i) {
        teleop::experiment::TrialRecord t;
        std::string why;
        if (!teleop::experiment::parse_row(lines[i], t, &why)) fail_msg("row %zu: %s", i, why.c_str());
        assert_int_equal(t.trial, i);
    }
    std::ifstream side(dir + "/session.json");
    const json j = json::parse(side, nullptr, false);
    assert_int_equal(j["resumed_unix_ns"].size(), 1);
    bool cut = false;
    for (const json& e : j["events"]) cut = cut || e["event"] == "cut";
    assert_true(cut);
}

// The station yields to the loops: SCHED_BATCH at nice 10, its defaults (docs/station.md).
static void the_station_runs_out_of_the_loops_way(void**) {
    const pid_t pid = children().back();  // start_rig starts the station last
    assert_int_equal(sched_getscheduler(pid), SCHED_BATCH);
    errno = 0;
    assert_int_equal(getpriority(PRIO_PROCESS, pid), 10);
    assert_int_equal(errno, 0);
}

// A session the procedure leads: the steps out of turn are refused with what to do instead, the
// answer goes to disk before the procedure moves on, and a resumed session stands where it stood.
static void the_procedure_refuses_steps_out_of_turn(void**) {
    const std::string start = R"({"participant":"P10","experiment":"exp2","seed":4,"mapping_order":["constant"]})";
    expect_error(http(port(), "POST", "/api/session/start", R"({"participant":"P10","experiment":"exp2","seed":4,"mapping_order":["up"]})"),
                 400, "mapping_order");
    HttpReply a = http(port(), "POST", "/api/session/start", start);
    assert_int_equal(a.status, 200);
    assert_string_equal(json_of(a)["procedure"]["presentation"]["phase"].get<std::string>().c_str(), "training");
    expect_error(http(port(), "POST", "/api/session/trial", R"({"phase":"identification","object":"toy-egg","answer":"toy-egg"})"), 409,
                 "come from its procedure");
    expect_error(http(port(), "POST", "/api/session/answer", R"({"answer":"ocean-ball"})"), 409, "asks for no answer");
    expect_error(http(port(), "POST", "/api/session/answer", R"({"answer":7})"), 400, "an answer is");
    assert_int_equal(http(port(), "POST", "/api/session/next", "{}").status, 200);
    a = http(port(), "POST", "/api/session/next", "{}");
    assert_int_equal(a.status, 200);
    const json p = json_of(a)["procedure"]["presentation"];
    assert_string_equal(p["phase"].get<std::string>().c_str(), "training-test");
    expect_error(http(port(), "POST", "/api/session/next", "{}"), 409, "asks for an answer");
    expect_error(http(port(), "POST", "/api/session/answer", R"({"answer":"toy-egg"})"), 400, "not one of this trial's");
    const std::string object = p["object"];
    a = http(port(), "POST", "/api/session/answer", json({{"answer", object}}).dump());
    assert_int_equal(a.status, 200);
    assert_int_equal(json_of(a)["trial"]["trial"].get<int>(), 1);
    assert_int_equal(json_of(a)["trial"]["correct"].get<int>(), 1);
    const json after = json_of(a)["procedure"]["presentation"];
    assert_string_equal(after["phase"].get<std::string>().c_str(), "identification");
    assert_int_equal(http(port(), "POST", "/api/session/end", "{}").status, 200);
    expect_error(http(port(), "POST", "/api/session/next", "{}"), 409, "no session is open");
    // resumed: the recorded answer replayed, the same identification trial next
    a = http(port(), "POST", "/api/session/start", start);
    assert_int_equal(a.status, 200);
    assert_int_equal(json_of(a)["trials"].get<int>(), 1);
    const json resumed = json_of(a)["procedure"]["presentation"];
    assert_string_equal(resumed["phase"].get<std::string>().c_str(), "identification");
    assert_string_equal(resumed["object"].get<std::string>().c_str(), after["object"].get<std::string>().c_str());
    assert_int_equal(http(port(), "POST", "/api/session/end", "{}").status, 200);
}

// The test's own WebSocket reader: two messages in one read (an answer, then a telemetry frame)
// are two messages. It used to hand out the second and lose the first, which made
// malformed_websocket_messages miss the box's answer now and then.
static void the_test_client_keeps_both_of_two_messages_in_one_read(void**) {
    int sv[2];
    assert_int_equal(socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
    const std::string answer = R"({"type":"answer"})", frame = R"({"type":"frame"})";
    std::string both;
    for (const std::string* m : {&answer, &frame}) both += std::string{'\x81', static_cast<char>(m->size())} + *m;
    assert_true(send_all(sv[1], both));  // one write: one read takes both
    Ws w;
    w.fd = sv[0];
    assert_string_equal(w.next_text(5).c_str(), answer.c_str());
    assert_string_equal(w.next_text(5).c_str(), frame.c_str());
    close(sv[1]);
}

int main() {
    if (const char* f = std::getenv("STATION_TEST")) cmocka_set_test_filter(f);  // one test while debugging
    const CMUnitTest tests[] = {
        cmocka_unit_test(the_test_client_keeps_both_of_two_messages_in_one_read),
        cmocka_unit_test(unknown_routes_and_methods),
        cmocka_unit_test(a_path_that_is_not_utf8_is_answered),
        cmocka_unit_test(malformed_http_and_json),
        cmocka_unit_test(commands_in_the_wrong_state),
        cmocka_unit_test(malformed_websocket_messages),
        cmocka_unit_test(a_client_that_stops_reading_blocks_nobody),
        cmocka_unit_test(fifty_clients_at_once),
        cmocka_unit_test(no_recorded_answer_is_lost),
        cmocka_unit_test(the_procedure_refuses_steps_out_of_turn),
        cmocka_unit_test(the_station_runs_out_of_the_loops_way),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
