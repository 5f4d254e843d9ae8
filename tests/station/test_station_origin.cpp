// Another site's page in the operator's browser may aim requests at the station on 127.0.0.1
// (docs/security.md). The station refuses a Host that is not a loopback name when it has no token
// (DNS rebinding), an Origin that is neither its own nor allowed (cross-site requests and
// WebSocket hijacking), and takes its token only whole (query, Bearer, or the cookie pair).
// First the checks alone (tools/station/request.hpp), then through a running teleop-station.
#include "tests/station/station_rig.hpp"
#include "tools/station/request.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop::station;
using namespace station_test;

static void host_names_that_are_loopback_and_those_that_only_look_it(void**) {
    for (const char* h : {"127.0.0.1", "127.0.0.1:8080", "localhost:8080", "localhost", "[::1]:8080", "127.1.2.3:1"})
        if (!host_ok(h, false)) fail_msg("refused %s", h);
    for (const char* h : {"evil.example", "evil.example:8080", "127.0.0.1.evil.example:8080", "127.evil:8080", "", "[::1", "localhost.evil:80",
                          "10.0.0.1:8080", "[::2]:8080"})
        if (host_ok(h, false)) fail_msg("took %s", h);
    assert_true(host_ok("rig-master.lab:8080", true));  // with a token, the token decides
}

static void origins_own_allowed_and_foreign(void**) {
    const std::vector<std::string> allowed{"https://app.foxglove.dev"};
    assert_true(origin_ok("", "127.0.0.1:8080", allowed));  // curl, the tools: no Origin
    assert_true(origin_ok("http://127.0.0.1:8080", "127.0.0.1:8080", allowed));
    assert_true(origin_ok("https://app.foxglove.dev", "127.0.0.1:8080", allowed));
    assert_false(origin_ok("http://evil.example", "127.0.0.1:8080", allowed));
    assert_false(origin_ok("http://127.0.0.1:9999", "127.0.0.1:8080", allowed));  // another port is another origin
    assert_false(origin_ok("https://127.0.0.1:8080", "127.0.0.1:8080", allowed));
    assert_false(origin_ok("null", "127.0.0.1:8080", allowed));                  // a sandboxed or file: page
    assert_false(origin_ok("http://", "", allowed));
}

static void the_token_only_whole(void**) {
    const std::string t = "s3cret-token";
    assert_true(token_ok("/api/state?token=s3cret-token", "", "", t));
    assert_true(token_ok("/ws?a=1&token=s3cret-token", "", "", t));
    assert_true(token_ok("/", "Bearer s3cret-token", "", t));
    assert_true(token_ok("/", "", "theme=dark; station_token=s3cret-token", t));
    assert_true(token_ok("/", "", "station_token=s3cret-token;x=1", t));
    assert_false(token_ok("/", "", "station_token=s3cret-tokenXYZ", t));  // a prefix was enough before
    assert_false(token_ok("/", "", "xstation_token=s3cret-token", t));    // another cookie's name
    assert_false(token_ok("/", "", "station_token=s3cret-toke", t));
    assert_false(token_ok("/?token=s3cret-tokenX", "Bearer s3cret-tokenX", "", t));
    assert_false(token_ok("/?xtoken=s3cret-token", "Basic s3cret-token", "", t));
    assert_true(token_ok("/", "", "", ""));  // no token: none needed
    assert_true(same_secret("abc", "abc"));
    assert_false(same_secret("abc", "abd"));
    assert_false(same_secret("abc", "abcd"));
}

namespace {

std::string get(const std::string& path, const std::string& headers) {
    return "GET " + path + " HTTP/1.1\r\n" + headers + "Connection: close\r\n\r\n";
}
std::string post(const std::string& path, const std::string& headers, const std::string& body) {
    return "POST " + path + " HTTP/1.1\r\n" + headers + "Content-Type: application/json\r\nContent-Length: " +
           std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n" + body;
}
std::string upgrade(const std::string& headers) {
    return "GET /ws HTTP/1.1\r\n" + headers + "Upgrade: websocket\r\nConnection: Upgrade\r\n"
           "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n";
}
// The status of one raw request, and the body must name `text` when it is refused.
void expect(int port, const std::string& raw, int status, const char* text = nullptr) {
    const HttpReply r = http(port, "", "", "", raw);
    if (r.status != status || (text && r.body.find(text) == std::string::npos))
        fail_msg("wanted %d%s%s, got %d: %s\nrequest:\n%s", status, text ? " naming " : "", text ? text : "", r.status, r.body.c_str(), raw.c_str());
}
int foreign_requests(int port) {
    const nlohmann::json j = json_of(http(port, "GET", "/api/stats"));
    return j.is_discarded() ? -1 : j["foreign_requests"].get<int>();
}

}  // namespace

static void a_running_station_refuses_other_sites_pages(void**) {
    Scratch s;
    Rig rig = start_rig(s, "org" + std::to_string(getpid()), "seed = 1", nullptr, {"--allow-origin", "https://app.foxglove.dev"});
    if (rig.http_port < 0) fail_msg("%s", rig.why.c_str());
    const int port = rig.http_port;
    const std::string own = "Host: 127.0.0.1:" + std::to_string(port) + "\r\n";
    const std::string own_origin = own + "Origin: http://127.0.0.1:" + std::to_string(port) + "\r\n";
    const std::string body = R"({"participant":"P1","experiment":"exp2","seed":1,"manual":true})";

    expect(port, get("/api/state", own), 200);
    expect(port, get("/", "Host: localhost:" + std::to_string(port) + "\r\n"), 200);
    expect(port, get("/api/state", "Host: evil.example:" + std::to_string(port) + "\r\n"), 403, "DNS-rebinding");
    expect(port, get("/", "Host: 127.0.0.1.evil.example\r\n"), 403, "is not a loopback name");
    // a cross-site POST that would start a session, and a WebSocket from another site's page
    expect(port, post("/api/session/start", own + "Origin: http://evil.example\r\n", body), 403, "is another site");
    expect(port, upgrade(own + "Origin: http://evil.example\r\n"), 403, "--allow-origin http://evil.example");
    assert_int_equal(foreign_requests(port), 4);
    // the station's own page and an allowed one are served; nothing of the refused ones happened
    expect(port, upgrade(own_origin), 101);
    expect(port, upgrade(own + "Origin: https://app.foxglove.dev\r\n"), 101);
    const nlohmann::json none = json_of(http(port, "GET", "/api/session"));
    if (!none.is_null()) fail_msg("a refused request started a session: %s", none.dump().c_str());
    // the same POST from the station's own page starts it: the refusal was the Origin's
    expect(port, post("/api/session/start", own_origin, body), 200);
    assert_false(json_of(http(port, "GET", "/api/session")).is_null());
    assert_int_equal(foreign_requests(port), 4);
}

static void with_a_token_the_token_decides(void**) {
    Scratch s;
    Rig rig = start_rig(s, "tok" + std::to_string(getpid()), "seed = 1", nullptr, {"--token", "s3cret-token"});
    if (rig.http_port < 0) fail_msg("%s", rig.why.c_str());
    const int port = rig.http_port;
    const std::string any_host = "Host: rig-master.lab:" + std::to_string(port) + "\r\n";
    expect(port, get("/api/state", any_host), 401, "needs its token");
    expect(port, get("/api/state?token=s3cret-token", any_host), 200);
    expect(port, get("/api/state", any_host + "Cookie: station_token=s3cret-token\r\n"), 200);
    expect(port, get("/api/state", any_host + "Cookie: station_token=s3cret-tokenXYZ\r\n"), 401);
    expect(port, get("/api/state", any_host + "Cookie: xstation_token=s3cret-token\r\n"), 401);
    expect(port, get("/api/state", any_host + "Authorization: Bearer s3cret-token\r\n"), 200);
    // the token does not make another site's page welcome
    expect(port, upgrade(any_host + "Origin: http://evil.example\r\nCookie: station_token=s3cret-token\r\n"), 403, "is another site");
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(host_names_that_are_loopback_and_those_that_only_look_it),
        cmocka_unit_test(origins_own_allowed_and_foreign),
        cmocka_unit_test(the_token_only_whole),
        cmocka_unit_test_teardown(a_running_station_refuses_other_sites_pages, stop_all),
        cmocka_unit_test_teardown(with_a_token_the_token_decides, stop_all),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
