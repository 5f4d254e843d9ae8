// The station's input (docs/station.md "HTTP and WebSocket"): HTTP requests through its router
// (raw bytes through Beast's parser, as the server reads them, then the path and token checks and
// Station::handle; and requests built with the session API's shapes: participant, experiment,
// seed, mapping order, answers, trials, commands), WebSocket messages through Station::on_message,
// and the boxes' telemetry it samples. The rig is fake but real where the station touches it: two
// telemetry segments (one of teleopd's field types, one of another build's: every field f64, so
// NaN and 1e300 reach the frame's conversions) and their command rings, drained by a fake box that
// acknowledges each record (accepted or refused as the input says), plus forged acknowledgements.
// Properties: every request is answered exactly once (at once, or when its command is acknowledged
// or times out) with a known status and a JSON body; every WebSocket message and frame is JSON;
// an answer recorded (200) is on disk: trials.csv holds exactly that many rows.
#include <unistd.h>

#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <string>
#include <vector>

#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "ipc/command_drain.hpp"
#include "ipc/command_ring.hpp"
#include "ipc/telemetry_writer.hpp"
#include "tests/fuzz/fuzz_check.hpp"
#include "tests/fuzz/station_fakes.hpp"
#include "tools/experiment/session_record.hpp"
#include "tools/station/request.hpp"
#include "tools/station/station.hpp"

using namespace teleop;
using nlohmann::json;
namespace http = boost::beast::http;

using namespace fuzz_station;

namespace {

const char* const kToken = "fuzz-token-1";

std::string g_root, g_sessions, g_www;
Box g_boxes[3];  // master (teleopd's types), master (all f64), slave

const char* const kPaths[] = {"/", "/experimenter", "/station.js", "/api/state", "/api/config", "/api/stats", "/api/session",
                              "/api/command", "/api/session/start", "/api/session/next", "/api/session/answer",
                              "/api/session/trial", "/api/session/end", "/ws", "/api/", "/../etc/passwd", "/index.html"};
const char* const kMethods[] = {"GET", "POST", "PUT", "DELETE", "HEAD", "OPTIONS"};
const char* const kKeys[] = {"participant", "experiment", "seed", "mapping_order", "object", "manual", "answer", "command",
                             "value", "box", "type", "trial", "source", "phase", "block", "mapping", "correct", "response_s",
                             "kp_reference_deg_per_m", "kp_comparison_deg_per_m", "comparison_first", "ks_paper",
                             "t_start_unix_ns", "t_end_unix_ns"};
const char* const kWords[] = {"exp1", "exp2", "constant", "variable", "first", "second", "ocean-ball", "tennis-ball",
                              "plush-doll", "toy-egg", "precontact", "status", "mapping", "kp", "object", "stop", "master",
                              "slave", "ping", "command", "p1", "P-2.x", "staircase", "training", "training-test",
                              "identification", "station", "", "a,b", "x\ny"};

template <std::size_t N>
const char* pick(FuzzedDataProvider& in, const char* const (&from)[N]) {
    return from[in.ConsumeIntegralInRange<std::size_t>(0, N - 1)];
}

// A JSON value with the session API's shapes: mostly its keys and words, sometimes anything.
json value(FuzzedDataProvider& in, int depth) {
    switch (in.ConsumeIntegralInRange<int>(0, 9)) {
        case 0: return nullptr;
        case 1: return in.ConsumeBool();
        case 2: return in.ConsumeIntegralInRange<std::int64_t>(-3, 20);
        case 3: return in.ConsumeIntegral<std::int64_t>();
        case 4: return in.ConsumeFloatingPoint<double>();
        case 5: return in.ConsumeRandomLengthString(40);  // may be invalid UTF-8: dumped with replacement below
        case 6: {
            json a = json::array();
            const int n = depth > 2 ? 0 : in.ConsumeIntegralInRange<int>(0, 3);
            for (int i = 0; i < n; ++i) a.push_back(value(in, depth + 1));
            return a;
        }
        case 7: {
            json o = json::object();
            const int n = depth > 2 ? 0 : in.ConsumeIntegralInRange<int>(0, 4);
            for (int i = 0; i < n; ++i) o[pick(in, kKeys)] = value(in, depth + 1);
            return o;
        }
        default: return pick(in, kWords);
    }
}

json request_object(FuzzedDataProvider& in) {
    json o = json::object();
    const int n = in.ConsumeIntegralInRange<int>(0, 6);
    for (int i = 0; i < n; ++i) o[in.ConsumeBool() ? pick(in, kKeys) : in.ConsumeRandomLengthString(12)] = value(in, 1);
    return o;
}

std::string text_of(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

std::size_t rows_of(const std::string& dir) {
    std::ifstream f(dir + "/" + experiment::kTrialsFile);
    std::size_t lines = 0;
    for (std::string l; std::getline(f, l);) ++lines;
    return lines ? lines - 1 : 0;
}

struct Harness {
    station::Station& st;
    std::uint64_t asked = 0, answered = 0;
    const bool trace = std::getenv("FUZZ_STATION_TRACE") != nullptr;  // each request and its answer, to stderr

    // One request; its answer is checked whenever it comes (commands wait for the box).
    void request(const std::string& method, const std::string& path, const std::string& body) {
        ++asked;
        const bool records = method == "POST" && (path == "/api/session/answer" || path == "/api/session/trial");
        st.handle(method, path, body, [this, records, path, method, body](station::Answer a) {
            ++answered;
            if (trace) std::fprintf(stderr, "%s %s %.80s -> %u %.160s\n", method.c_str(), path.c_str(), body.c_str(), a.status, a.body.c_str());
            FUZZ_REQUIRE(a.status == 200 || a.status == 400 || a.status == 404 || a.status == 405 || a.status == 409 ||
                         a.status == 500 || a.status == 503 || a.status == 504);
            if (a.content_type != "application/json") {
                FUZZ_REQUIRE(a.status == 200 && path.rfind("/api/", 0) != 0);  // a page's asset
                return;
            }
            const json j = json::parse(a.body, nullptr, false);
            FUZZ_REQUIRE(!j.is_discarded());
            if (a.status >= 400 && a.status != 409) FUZZ_REQUIRE(j.is_object() && j.contains("error") && j["error"].is_string());
            if (records && a.status == 200) {  // recorded: on disk, exactly that many rows
                const json t = path == "/api/session/answer" ? j["trial"] : j;
                FUZZ_REQUIRE(t.is_object() && t["trial"].is_number_unsigned());
                bool got = false;
                st.handle("GET", "/api/session", "", [&](station::Answer s) {
                    const json sj = json::parse(s.body, nullptr, false);
                    FUZZ_REQUIRE(sj.is_object() && sj["dir"].is_string());
                    FUZZ_REQUIRE(rows_of(sj["dir"].get<std::string>()) == t["trial"].get<std::size_t>());
                    got = true;
                });
                FUZZ_REQUIRE(got);
            }
        });
    }

    // Bytes as a client sent them: Beast's parser with the server's limits, then what the server
    // does with a request it accepted.
    void raw(const std::string& bytes) {
        boost::beast::error_code ec;
        http::request_parser<http::string_body> p;
        p.header_limit(8 * 1024);
        p.body_limit(64 * 1024);
        p.eager(true);
        p.put(boost::asio::buffer(bytes), ec);
        if (ec == http::error::need_more && p.got_some()) ec = {}, p.put_eof(ec);
        if (ec || !p.is_done()) return;
        const http::request<http::string_body>& req = p.get();
        const auto sv = [](boost::beast::string_view v) { return std::string_view(v.data(), v.size()); };
        const std::string_view target = sv(req.target()), auth = sv(req[http::field::authorization]),
                               cookie = sv(req[http::field::cookie]);
        const std::string path = station::path_of(target);
        FUZZ_REQUIRE(path.find('?') == std::string::npos);
        FUZZ_REQUIRE(station::token_ok(target, auth, cookie, ""));
        if (station::token_ok(target, auth, cookie, kToken)) {  // the token, whole, is somewhere in what was sent
            const std::string all = std::string(target) + std::string(auth) + std::string(cookie);
            FUZZ_REQUIRE(all.find(kToken) != std::string::npos);
        }
        const std::string_view host = sv(req[http::field::host]), origin = sv(req[http::field::origin]);
        const std::string foreign = station::foreign_page(host, origin, false, {});
        FUZZ_REQUIRE(foreign.empty() == (station::host_ok(host, false) && station::origin_ok(origin, host, {})));
        FUZZ_REQUIRE(station::foreign_page(host, "", true, {}).empty());  // with a token, Host alone never refuses
        request(std::string(req.method_string()), path, req.body());
    }
};

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    g_root = "/dev/shm/fuzz-station-" + std::to_string(getpid());
    g_sessions = g_root + "/sessions", g_www = g_root + "/www";
    std::filesystem::create_directories(g_www);
    for (const char* f : {"index.html", "experimenter.html", "station.js"}) std::ofstream(g_www + "/" + f) << "<p>" << f << "</p>\n";
    const std::string pid = std::to_string(getpid());
    g_boxes[0].name = "fzst-m-" + pid, g_boxes[1].name = "fzst-f-" + pid, g_boxes[1].f64 = true;
    g_boxes[2].name = "fzst-s-" + pid, g_boxes[2].master = false;
    std::atexit([] {
        std::error_code ec;
        std::filesystem::remove_all(g_root, ec);
    });
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    FuzzedDataProvider in(data, size);
    for (Box& b : g_boxes)
        if (!b.create()) std::abort();
    Box& master = g_boxes[in.ConsumeBool() ? 1 : 0];
    Box& slave = g_boxes[2];
    station::StationOptions o;
    o.master = master.name, o.slave = slave.name;
    o.sessions_dir = g_sessions;
    o.answers_from_buttons = in.ConsumeBool();
    o.context = {"sha256:fuzz", "fuzz", {{"master", o.master}, {"slave", o.slave}}};
    station::Assets assets;
    std::string why;
    if (!assets.load(g_www, &why)) std::abort();
    {
        station::Station st(o, std::move(assets));
        Harness h{st};
        FakeClient c1, c2;
        st.add(&c1), st.add(&c2);
        station::foxglove::Subscriptions fox;
        double now = 1.0;
        std::int64_t t = 0;
        st.tick(now);
        while (in.remaining_bytes() > 0) {
            switch (in.ConsumeIntegralInRange<int>(0, 10)) {
                case 0: h.raw(in.ConsumeRandomLengthString(2048)); break;
                case 1: {  // a request of the API's shape
                    const std::string method = in.ConsumeIntegralInRange<int>(0, 3) ? "POST" : pick(in, kMethods);
                    const std::string path = in.ConsumeIntegralInRange<int>(0, 7) ? pick(in, kPaths) : in.ConsumeRandomLengthString(64);
                    h.request(method, path, in.ConsumeBool() ? text_of(request_object(in)) : in.ConsumeRandomLengthString(256));
                    break;
                }
                case 2: {  // the procedure's own choices, as a participant answers
                    std::string choice = pick(in, kWords);
                    st.handle("GET", "/api/session", "", [&](station::Answer a) {
                        const json j = json::parse(a.body, nullptr, false);
                        if (!j.is_object() || !j["procedure"].is_object() || !j["procedure"]["presentation"].is_object()) return;
                        const json& c = j["procedure"]["presentation"]["choices"];
                        if (c.is_array() && !c.empty()) choice = c[in.ConsumeIntegralInRange<std::size_t>(0, c.size() - 1)];
                    });
                    h.request("POST", in.ConsumeBool() ? "/api/session/answer" : "/api/session/next", text_of({{"answer", choice}}));
                    break;
                }
                case 3: {  // a WebSocket message
                    FakeClient& c = in.ConsumeBool() ? c1 : c2;
                    json m = request_object(in);
                    if (in.ConsumeBool()) m["type"] = in.ConsumeBool() ? "command" : pick(in, kWords);
                    st.on_message(c, in.ConsumeBool() ? text_of(m) : in.ConsumeRandomLengthString(256));
                    break;
                }
                case 4: master.write(in, t += 1'000'000); break;
                case 5: slave.write(in, t += 1'000'000); break;
                case 6: {  // the box takes its commands: accepted, or refused for a reason
                    Box& b = in.ConsumeBool() ? master : slave;
                    b.verdict = static_cast<ipc::command::Reason>(in.ConsumeIntegralInRange<int>(0, ipc::command::kReasons - 1));
                    b.drain->drain(t);
                    break;
                }
                case 7: (in.ConsumeBool() ? master : slave).forge_ack(in); break;
                case 8: st.remove(&c2); break;  // a client gone, its answers still on the way
                case 10: {  // a Foxglove client's message: subscribe, unsubscribe, anything
                    json m = request_object(in);
                    m["op"] = in.ConsumeBool() ? "subscribe" : in.ConsumeBool() ? "unsubscribe" : pick(in, kWords);
                    if (in.ConsumeBool()) m["subscriptions"] = json::array({{{"id", in.ConsumeIntegralInRange<int>(-1, 3)}, {"channelId", in.ConsumeIntegralInRange<int>(-1, 4)}}});
                    if (in.ConsumeBool()) m["subscriptionIds"] = json::array({in.ConsumeIntegralInRange<int>(-1, 3)});
                    for (const std::string& r : fox.on_text(in.ConsumeBool() ? text_of(m) : in.ConsumeRandomLengthString(256))) {
                        const json j = json::parse(r, nullptr, false);
                        FUZZ_REQUIRE(j.is_object() && j["op"] == "status" && j["message"].is_string());
                    }
                    std::set<std::uint32_t> channels;  // one subscription per channel
                    for (const auto& [sub, ch] : fox.active()) FUZZ_REQUIRE(ch >= 1 && ch <= station::foxglove::kChannels && channels.insert(ch).second);
                    break;
                }
                default: st.tick(now += in.ConsumeIntegralInRange<int>(0, 3000) * 1e-3); break;
            }
        }
        // Every request answered exactly once: what waits for a box is acknowledged or times out.
        for (int i = 0; i < 4; ++i) master.drain->drain(t), slave.drain->drain(t), st.tick(now += 0.05);
        st.tick(now += 3.0);
        FUZZ_REQUIRE(h.answered == h.asked);
        st.remove(&c1), st.remove(&c2);
    }
    for (Box& b : g_boxes) b.destroy();
    std::error_code ec;
    std::filesystem::remove_all(g_sessions, ec);
    return 0;
}
