// The slave-side camera server (tools/teleop-camera) without a V4L2 device: its MJPEG framing
// (multipart/x-mixed-replace parts read back by a reader of the test's own), the whole-JPEG check
// that keeps frames the capture cut short off the stream, the [camera] config table and the stream
// URL the station takes from it, and the server's "no camera" answers (no device given; a device
// path that is not there; a config without one), unknown pages and bad configs refused. The encoder
// is test_station_camera_jpeg's; the capture needs a device: tests/rt-tier/test_rt_camera runs
// against vivid in make test-rt.
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "tests/station/station_rig.hpp"
#include "rt/config/config.hpp"
#include "tools/camera/mjpeg.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace station_test;
using namespace teleop::camera;

namespace {

// The JPEGs of a multipart body, by the boundary and each part's Content-Length; stops at the
// first part that is not framed as it should be.
std::vector<std::string> read_parts(const std::string& body, const std::string& boundary) {
    std::vector<std::string> out;
    std::size_t at = 0;
    for (;;) {
        const std::string open = "--" + boundary + "\r\n";
        if (body.compare(at, open.size(), open) != 0) return out;
        const std::size_t head_end = body.find("\r\n\r\n", at);
        if (head_end == std::string::npos) return out;
        const std::string head = body.substr(at, head_end - at);
        if (head.find("Content-Type: image/jpeg") == std::string::npos) return out;
        const std::size_t cl = head.find("Content-Length: ");
        if (cl == std::string::npos) return out;
        const std::size_t n = std::stoul(head.substr(cl + 16));
        const std::size_t data = head_end + 4;
        if (body.size() < data + n + 2 || body.compare(data + n, 2, "\r\n") != 0) return out;
        out.push_back(body.substr(data, n));
        at = data + n + 2;
    }
}

const std::string kJpeg1 = std::string("\xFF\xD8\xFF\xE0", 4) + "frame one" + std::string("\xFF\xD9", 2);
const std::string kJpeg2 = std::string("\xFF\xD8", 2) + std::string("--teleop-frame\r\n", 16) + std::string("\xFF\xD9", 2);

int start_camera(const Scratch& s, const std::vector<std::string>& args, std::string* why) {
    std::vector<std::string> argv{sys_test::bin("teleop-camera"), "--listen", "127.0.0.1:0"};
    argv.insert(argv.end(), args.begin(), args.end());
    std::string err;
    if (start(s, "camera", argv, &err).pid < 0) return *why = err, -1;
    const std::string marker = "listening on http://127.0.0.1:";
    teleop::test::wait_until([&] { return s.read("camera.log").find(marker) != std::string::npos; }, 20);
    const std::string log = s.read("camera.log");
    const std::size_t at = log.find(marker);
    if (at == std::string::npos) return *why = "no port printed: " + log, -1;
    return std::atoi(log.c_str() + at + marker.size());
}

std::string write_config(const Scratch& s, const std::string& name, const std::string& text) {
    const std::string path = s.dir + "/" + name;
    FILE* f = std::fopen(path.c_str(), "w");
    std::fputs(text.c_str(), f);
    std::fclose(f);
    return path;
}

const std::string kSlaveHead = "role = \"slave\"\n[devices]\nhand = \"emulated\"\n[link]\npeer = \"10.0.0.1\"\nkey_file = \"link.key\"\n";
const std::string kMaster = "role = \"master\"\n[devices]\nfalcon = \"emulated\"\n[link]\npeer = \"10.0.0.2\"\nkey_file = \"link.key\"\n";

teleop::config::TeleopConfig parsed(const std::string& text, const char* name) {
    teleop::config::TeleopConfig c;
    std::string err;
    if (!teleop::config::parse_config(text, name, &c, &err)) fail_msg("%s", err.c_str());
    return c;
}

}  // namespace

static void camera_table_and_stream_url(void**) {
    using teleop::config::camera_stream_url;
    std::string url = "x", why;
    // no camera configured: no URL, the page says "no camera"
    assert_true(camera_stream_url({parsed(kSlaveHead, "slave.toml"), parsed(kMaster, "master.toml")}, &url, &why));
    assert_string_equal(url.c_str(), "");
    const auto slave = parsed(kSlaveHead + "[camera]\ndevice = \"/dev/video0\"\nbind = \"10.0.0.2\"\nport = 8090\nwidth = 320\nheight = 240\nfps = 5\n", "slave.toml");
    assert_string_equal(slave.camera.device.c_str(), "/dev/video0");
    assert_int_equal(slave.camera.width, 320);
    assert_int_equal(slave.camera.fps, 5);
    assert_int_equal(slave.camera.jpeg_quality, 80);
    assert_true(camera_stream_url({slave}, &url, &why));
    assert_string_equal(url.c_str(), "http://10.0.0.2:8090/stream");
    // every interface: the host is the slave's address as the master's config names it
    const auto any = parsed(kSlaveHead + "[camera]\ndevice = \"/dev/video0\"\nbind = \"0.0.0.0\"\n", "slave.toml");
    assert_true(camera_stream_url({parsed(kMaster, "master.toml"), any}, &url, &why));
    assert_string_equal(url.c_str(), "http://10.0.0.2:8081/stream");
    assert_false(camera_stream_url({any}, &url, &why));
    assert_non_null(std::strstr(why.c_str(), "slave.toml: camera.bind = \"0.0.0.0\" names no address a browser can reach"));
    assert_false(camera_stream_url({slave, any}, &url, &why));
    assert_string_equal(why.c_str(), "slave.toml and slave.toml both set camera.device: say which stream with --camera URL");
    // bad values: the parser's own messages, on the key's line
    teleop::config::TeleopConfig c;
    assert_false(teleop::config::parse_config(kSlaveHead + "[camera]\ndevice = \"video0\"\n", "s.toml", &c, &why));
    assert_string_equal(why.c_str(), "s.toml:8: key 'camera.device': must be an absolute device path such as \"/dev/video0\" (\"\" for none), got \"video0\" (a string)");
    assert_false(teleop::config::parse_config(kSlaveHead + "[camera]\nfps = 0\n", "s.toml", &c, &why));
    assert_string_equal(why.c_str(), "s.toml:8: key 'camera.fps': 0 is outside [1, 60]");
    assert_false(teleop::config::parse_config(kSlaveHead + "[camera]\ndevise = \"/dev/video0\"\n", "s.toml", &c, &why));
    assert_non_null(std::strstr(why.c_str(), "unknown key 'camera.devise' (did you mean 'camera.device'?)"));
}

static void parts_frame_whole_jpegs(void**) {
    const std::string head = stream_head();
    assert_non_null(std::strstr(head.c_str(), "Content-Type: multipart/x-mixed-replace; boundary=teleop-frame\r\n"));
    assert_true(head.size() > 4 && head.compare(head.size() - 4, 4, "\r\n\r\n") == 0);
    // a JPEG holding the boundary's bytes is still one part: the length frames it, not a search
    const std::vector<std::string> got = read_parts(part(kJpeg1) + part(kJpeg2), std::string(kBoundary));
    assert_int_equal(got.size(), 2);
    assert_true(got[0] == kJpeg1);
    assert_true(got[1] == kJpeg2);
    const std::string p = part(kJpeg1);
    assert_true(p.compare(0, 16, "--teleop-frame\r\n") == 0);
    assert_non_null(std::strstr(p.c_str(), ("Content-Length: " + std::to_string(kJpeg1.size()) + "\r\n\r\n").c_str()));
    // with the capture and dequeue stamps: still one part each, framed by its length
    const std::string stamped = part(kJpeg1, kBoundary, 123456789, 123456999);
    assert_non_null(std::strstr(stamped.c_str(), "\r\nX-Capture-Monotonic-Ns: 123456789\r\nX-Dequeue-Monotonic-Ns: 123456999\r\n\r\n"));
    const std::vector<std::string> two = read_parts(stamped + part(kJpeg2, kBoundary, 0, 5), std::string(kBoundary));
    assert_int_equal(two.size(), 2);
    assert_true(two[0] == kJpeg1 && two[1] == kJpeg2);
}

static void only_whole_jpegs_are_sent(void**) {
    std::size_t n = 0;
    assert_true(whole_jpeg(kJpeg1, &n));
    assert_int_equal(n, kJpeg1.size());
    assert_true(whole_jpeg(kJpeg1 + std::string(5, '\0'), &n));  // the driver's padding is cut
    assert_int_equal(n, kJpeg1.size());
    assert_false(whole_jpeg(kJpeg1.substr(0, kJpeg1.size() - 1)));  // cut short: no EOI
    assert_false(whole_jpeg("GIF89a" + std::string("\xFF\xD9", 2)));
    assert_false(whole_jpeg(std::string("\xFF\xD8", 2)));
    assert_false(whole_jpeg(""));
}

static void no_camera_is_said(void**) {
    Scratch s;
    std::string why;
    const int port = start_camera(s, {}, &why);
    if (port <= 0) fail_msg("%s", why.c_str());
    HttpReply r = http(port, "GET", "/stream");
    assert_int_equal(r.status, 503);
    assert_non_null(std::strstr(r.body.c_str(), "no camera: no --device given"));
    r = http(port, "GET", "/elsewhere");
    assert_int_equal(r.status, 404);
    assert_non_null(std::strstr(r.body.c_str(), "/stream"));
    stop_all(nullptr);
    // a device path that is not there: named once the capture thread tried it
    Scratch s2;
    const int port2 = start_camera(s2, {"--device", "/dev/teleop-no-such-video"}, &why);
    if (port2 <= 0) fail_msg("%s", why.c_str());
    assert_true(teleop::test::wait_until([&] {
        r = http(port2, "GET", "/snapshot.jpg");
        return r.status == 503 && r.body.find("/dev/teleop-no-such-video: open") != std::string::npos;
    }, 20));
    stop_all(nullptr);
    // from a box config without camera.device: the 503 names the file
    Scratch s3;
    const std::string cfg = write_config(s3, "slave.toml", kSlaveHead);
    const int port3 = start_camera(s3, {"--config", cfg}, &why);
    if (port3 <= 0) fail_msg("%s", why.c_str());
    r = http(port3, "GET", "/stream");
    assert_int_equal(r.status, 503);
    assert_non_null(std::strstr(r.body.c_str(), ("no camera: no camera.device in " + cfg).c_str()));
    stop_all(nullptr);
}

// The station shows the stream its box configs name (no --camera), --camera overrides them, and a
// wildcard bind it cannot turn into an address stops it at start, saying what to give.
static void station_takes_the_stream_from_the_configs(void**) {
    Scratch s;
    const std::string master = write_config(s, "master.toml", kMaster);
    const std::string slave = write_config(s, "slave.toml", kSlaveHead + "[camera]\ndevice = \"/dev/video0\"\nbind = \"0.0.0.0\"\nport = 8090\n");
    const std::string none = write_config(s, "plain.toml", kSlaveHead);
    const auto camera_of = [&](const std::vector<std::string>& args) {
        Rig rig;
        std::vector<std::string> a{"--master", "-", "--slave", "-"};
        a.insert(a.end(), args.begin(), args.end());
        start_station(s, a, rig);
        if (rig.http_port <= 0) fail_msg("%s", rig.why.c_str());
        const HttpReply r = http(rig.http_port, "GET", "/api/config");
        stop_all(nullptr);
        const nlohmann::json j = nlohmann::json::parse(r.body, nullptr, false);
        return j.contains("camera") && j["camera"].is_string() ? j["camera"].get<std::string>() : std::string("(none)");
    };
    assert_string_equal(camera_of({"--config", master, "--config", slave}).c_str(), "http://10.0.0.2:8090/stream");
    assert_string_equal(camera_of({"--config", master, "--config", slave, "--camera", "http://cam:1/x"}).c_str(), "http://cam:1/x");
    assert_string_equal(camera_of({"--config", master, "--config", none}).c_str(), "(none)");
    std::string err;
    Child c = start(s, "station", {sys_test::bin("teleop-station"), "--listen", "127.0.0.1:0", "--master", "-", "--slave", "-", "--config", slave}, &err);
    assert_true(c.pid > 0);
    assert_true(teleop::tools::wait_for(c, 20));
    assert_int_equal(c.status, 1);
    assert_non_null(std::strstr(s.read("station.log").c_str(), "slave.toml: camera.bind = \"0.0.0.0\" names no address a browser can reach"));
}

// A config teleop-camera cannot use stops it at once, with the parser's message (exit 64).
static void bad_config_is_refused(void**) {
    Scratch s;
    const std::string cfg = write_config(s, "slave.toml", kSlaveHead + "[camera]\nport = 0\n");
    std::string err;
    Child c = start(s, "camera", {sys_test::bin("teleop-camera"), "--config", cfg}, &err);
    assert_true(c.pid > 0);
    assert_true(teleop::tools::wait_for(c, 20));
    assert_int_equal(c.status, 64);
    assert_non_null(std::strstr(s.read("camera.log").c_str(), (cfg + ":8: key 'camera.port': 0 is outside [1, 65535]").c_str()));
    c = start(s, "camera", {sys_test::bin("teleop-camera"), "--fps", "61"}, &err);
    assert_true(teleop::tools::wait_for(c, 20));
    assert_int_equal(c.status, 64);
    assert_non_null(std::strstr(s.read("camera.log").c_str(), "--fps wants 1..60, got '61'"));
}

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test(parts_frame_whole_jpegs),
        cmocka_unit_test(only_whole_jpegs_are_sent),
        cmocka_unit_test(camera_table_and_stream_url),
        cmocka_unit_test_teardown(no_camera_is_said, stop_all),
        cmocka_unit_test_teardown(bad_config_is_refused, stop_all),
        cmocka_unit_test_teardown(station_takes_the_stream_from_the_configs, stop_all),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
