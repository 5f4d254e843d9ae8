// The slave-side camera server (tools/teleop-camera) without a V4L2 device: its MJPEG framing
// (multipart/x-mixed-replace parts read back by a reader of the test's own), the whole-JPEG check
// that keeps frames the capture cut short off the stream, and the server's "no camera" answers
// (no device given; a device path that is not there), unknown pages refused. The capture itself
// needs a device: the vivid driver of the real-kernel tier (not yet there, docs/station.md).
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "tests/station/station_rig.hpp"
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

}  // namespace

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
}

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test(parts_frame_whole_jpegs),
        cmocka_unit_test(only_whole_jpegs_are_sent),
        cmocka_unit_test_teardown(no_camera_is_said, stop_all),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
