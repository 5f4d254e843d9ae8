// teleop-camera against a real V4L2 driver: the kernel's vivid test driver, which offers
// uncompressed formats only, so the server captures YUYV and encodes JPEG itself. Runs inside the
// rt tier's VM (make test-rt, tools/rt-tier/vm-camera.sh loads vivid); on a machine without a vivid
// capture node every test is skipped and says so. The server is started from a box config's
// [camera] table; its stream is read for RT_CAMERA_S seconds (default 6) by a reader of the test's
// own: multipart framing, each part decoded by libjpeg at the configured size with vivid's colour
// bars where they belong, the frame count and rate (never above camera.fps), and the capture-to-
// receipt latency from each part's dequeue stamp; a snapshot. Then the 503 for a device that is not there.
// Figures are printed as `key: value`; none is asserted but the rate cap.
#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/wait.hpp"
#include "tools/camera/jpeg.hpp"
#include "tools/camera/mjpeg.hpp"
#include "tools/camera/v4l2_capture.hpp"
#include "tools/common/child.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop::camera;
using teleop::tools::Child;

namespace {

std::string env(const char* k, const char* dflt) {
    const char* v = std::getenv(k);
    return v && *v ? v : dflt;
}

double mono_s() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// The first vivid video capture node, "" if none.
std::string vivid_node() {
    for (int i = 0; i < 64; ++i) {
        const std::string dev = "/dev/video" + std::to_string(i);
        const int fd = ::open(dev.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
        if (fd < 0) continue;
        v4l2_capability cap{};
        const bool ok = ioctl(fd, VIDIOC_QUERYCAP, &cap) == 0 && std::strcmp(reinterpret_cast<const char*>(cap.driver), "vivid") == 0 &&
                        ((cap.capabilities & V4L2_CAP_DEVICE_CAPS ? cap.device_caps : cap.capabilities) & V4L2_CAP_VIDEO_CAPTURE);
        ::close(fd);
        if (ok) return dev;
    }
    return "";
}

#define NEED_VIVID(dev)                                                                                     \
    const std::string dev = vivid_node();                                                                   \
    do {                                                                                                    \
        if (dev.empty()) {                                                                                  \
            print_message("no vivid capture node (/dev/videoN, driver vivid): skipped (runs in make test-rt)\n"); \
            skip();                                                                                         \
        }                                                                                                   \
    } while (0)

std::vector<Child>& children() {
    static std::vector<Child> c;
    return c;
}
int stop_children(void**) {
    for (Child& c : children()) {
        teleop::tools::signal(c, SIGTERM);
        if (!teleop::tools::wait_for(c, 10)) teleop::tools::signal(c, SIGKILL), teleop::tools::wait_for(c, 5);
    }
    children().clear();
    return 0;
}

std::string slurp(const std::string& path) {
    std::ifstream in(path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// teleop-camera with `args`; the port it printed (it listens on port 0), or -1 and *why.
int start_camera(const std::vector<std::string>& args, const std::string& log, std::string* why) {
    std::vector<std::string> argv{env("RT_CAMERA_BIN", "build/bin/teleop-camera")};
    argv.insert(argv.end(), args.begin(), args.end());
    Child c = teleop::tools::spawn("teleop-camera", argv, log, why);
    if (c.pid < 0) return -1;
    children().push_back(c);
    const std::string marker = "listening on http://127.0.0.1:";
    teleop::test::wait_until([&] { return slurp(log).find(marker) != std::string::npos; }, 30);
    const std::string out = slurp(log);
    const std::size_t at = out.find(marker);
    if (at == std::string::npos) return *why = "teleop-camera printed no port: " + out, -1;
    return std::atoi(out.c_str() + at + marker.size());
}

int connect_to(int port) {
    const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (fd < 0 || connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
        if (fd >= 0) close(fd);
        return -1;
    }
    return fd;
}

struct Part {
    std::string jpeg;
    double received_s = 0;        // CLOCK_MONOTONIC when its last byte arrived
    std::uint64_t capture_ns = 0, dequeue_ns = 0;  // its X-Capture-Monotonic-Ns, X-Dequeue-Monotonic-Ns
};

std::uint64_t stamp(const std::string& head, std::string_view name) {
    const std::size_t at = head.find(std::string(name) + ": ");
    return at == std::string::npos ? 0 : std::stoull(head.substr(at + name.size() + 2));
}

// GET `target`, reading for at most span_s: the HTTP head and the parts that arrived whole.
// `framing` says what was wrong with the first part that was not framed as it should be.
struct Stream {
    std::string head, framing;
    std::vector<Part> parts;
    double first_byte_s = 0;
};
Stream fetch(int port, const std::string& target, double span_s) {
    Stream st;
    const int fd = connect_to(port);
    if (fd < 0) return st.framing = "cannot connect", st;
    const std::string req = "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
    if (write(fd, req.data(), req.size()) != static_cast<ssize_t>(req.size())) return close(fd), st.framing = "write failed", st;
    std::string buf;
    std::size_t at = 0;
    const std::string open = "--" + std::string(kBoundary) + "\r\n";
    const double end = mono_s() + span_s;
    char chunk[65536];
    for (;;) {
        const double left = end - mono_s();
        if (left <= 0) break;
        pollfd p{fd, POLLIN, 0};
        if (poll(&p, 1, static_cast<int>(left * 1000) + 1) <= 0) break;
        const ssize_t n = read(fd, chunk, sizeof chunk);
        if (n <= 0) break;
        const double now = mono_s();
        if (buf.empty()) st.first_byte_s = now;
        buf.append(chunk, static_cast<std::size_t>(n));
        if (st.head.empty()) {
            const std::size_t e = buf.find("\r\n\r\n");
            if (e == std::string::npos) continue;
            st.head = buf.substr(0, e + 4);
            at = e + 4;
        }
        while (st.framing.empty() && st.head.find("multipart/x-mixed-replace") != std::string::npos) {
            if (buf.size() - at < open.size()) break;
            if (buf.compare(at, open.size(), open) != 0) { st.framing = "no boundary line at byte " + std::to_string(at); break; }
            const std::size_t he = buf.find("\r\n\r\n", at);
            if (he == std::string::npos) break;
            const std::string h = buf.substr(at, he - at);
            const std::size_t cl = h.find("Content-Length: ");
            if (h.find("Content-Type: image/jpeg") == std::string::npos || cl == std::string::npos) { st.framing = "part head without type or length: " + h; break; }
            const std::size_t len = std::stoul(h.substr(cl + 16));
            if (buf.size() < he + 4 + len + 2) break;
            if (buf.compare(he + 4 + len, 2, "\r\n") != 0) { st.framing = "part not ended by CRLF after its Content-Length"; break; }
            Part pt;
            pt.jpeg = buf.substr(he + 4, len);
            pt.received_s = now;
            pt.capture_ns = stamp(h, kCaptureHeader);
            pt.dequeue_ns = stamp(h, kDequeueHeader);
            st.parts.push_back(std::move(pt));
            at = he + 4 + len + 2;
        }
    }
    close(fd);
    if (st.head.empty()) st.head = buf;  // an answer with no blank line yet: as much as came
    else if (st.head.find("multipart") == std::string::npos) st.head += buf.substr(at);  // a plain answer: with its body
    return st;
}

// vivid's default picture, "75% Colorbar": eight bars across, white, yellow, cyan, green, magenta,
// red, blue, black. R, G, B of each: high (1) or low (0).
constexpr int kBars[8][3] = {{1, 1, 1}, {1, 1, 0}, {0, 1, 1}, {0, 1, 0}, {1, 0, 1}, {1, 0, 0}, {0, 0, 1}, {0, 0, 0}};

// "" if the bars are where they should be at mid-height, else what was seen.
std::string bars_seen(const Decoded& d) {
    std::string wrong, seen;
    const std::uint32_t y = d.height / 2;
    for (int b = 0; b < 8; ++b) {
        const std::uint32_t x = static_cast<std::uint32_t>((2 * b + 1) * d.width / 16);
        const unsigned char* p = &d.rgb[(static_cast<std::size_t>(y) * d.width + x) * 3];
        char t[48];
        std::snprintf(t, sizeof t, "%s(%d,%d,%d)", b ? " " : "", p[0], p[1], p[2]);
        seen += t;
        for (int c = 0; c < 3; ++c)
            if (kBars[b][c] ? p[c] < 140 : p[c] > 70) wrong = "bar " + std::to_string(b);
    }
    return wrong.empty() ? "" : wrong + " off; bars at mid-height (R,G,B): " + seen;
}

}  // namespace

// vivid offers uncompressed formats only: the encoding path is what a vivid run tests.
static void vivid_offers_no_mjpeg(void**) {
    NEED_VIVID(dev);
    const int fd = ::open(dev.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    assert_true(fd >= 0);
    std::string formats;
    bool yuyv = false, compressed = false;
    int n = 0;
    for (std::uint32_t i = 0;; ++i) {
        v4l2_fmtdesc d{};
        d.index = i;
        d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (ioctl(fd, VIDIOC_ENUM_FMT, &d) != 0) break;
        formats += (formats.empty() ? "" : " ") + fourcc_text(d.pixelformat);
        ++n;
        yuyv = yuyv || d.pixelformat == V4L2_PIX_FMT_YUYV;
        compressed = compressed || d.pixelformat == V4L2_PIX_FMT_MJPEG || d.pixelformat == V4L2_PIX_FMT_JPEG;
    }
    ::close(fd);
    std::printf("camera_device: %s\ncamera_vivid_format_count: %d\ncamera_vivid_mjpeg: %s\ncamera_vivid_formats: %s\n", dev.c_str(), n,
                compressed ? "yes" : "no", formats.c_str());
    assert_true(yuyv);
    assert_false(compressed);
}

static void vivid_stream_is_jpeg_at_the_configured_size(void**) {
    NEED_VIVID(dev);
    const std::string size = env("RT_CAMERA_SIZE", "640x480");
    const unsigned w = static_cast<unsigned>(std::atoi(size.c_str())), h = static_cast<unsigned>(std::atoi(size.c_str() + size.find('x') + 1));
    const int fps = std::atoi(env("RT_CAMERA_FPS", "10").c_str());
    const double span = std::atof(env("RT_CAMERA_S", "6").c_str());
    // the server from a box config's [camera] table, as on the rig (the port from --listen: 0)
    char dir[] = "/tmp/rt-camera-XXXXXX";
    assert_non_null(mkdtemp(dir));
    const std::string cfg = std::string(dir) + "/slave.toml";
    std::ofstream(cfg) << "role = \"slave\"\n[devices]\nhand = \"emulated\"\n[link]\npeer = \"10.0.0.1\"\nkey_file = \"link.key\"\n"
                       << "[camera]\ndevice = \"" << dev << "\"\nwidth = " << w << "\nheight = " << h << "\nfps = " << fps << "\n";
    std::string why;
    const int port = start_camera({"--config", cfg, "--listen", "127.0.0.1:0"}, std::string(dir) + "/camera.log", &why);
    if (port <= 0) fail_msg("%s", why.c_str());
    // The server listens before its capture thread has opened the device, and answers 503 "not
    // opened yet" until then (a client retries): asked again until it streams or says anything else.
    Stream st;
    teleop::test::wait_until([&] {
        st = fetch(port, "/stream", span);
        return st.head.find("not opened yet") == std::string::npos;
    }, 20);
    std::printf("%s", slurp(std::string(dir) + "/camera.log").c_str());
    if (st.head.find("200 OK") == std::string::npos) fail_msg("no stream: %s", st.head.c_str());
    assert_non_null(std::strstr(st.head.c_str(), "Content-Type: multipart/x-mixed-replace; boundary=teleop-frame"));
    if (!st.framing.empty()) fail_msg("framing: %s", st.framing.c_str());
    std::size_t bytes = 0;
    std::vector<double> lat_ms, stamp_ms;  // dequeue (server) to receipt; the driver's stamp to receipt
    for (std::size_t i = 0; i < st.parts.size(); ++i) {
        Decoded d;
        if (!decode_jpeg(st.parts[i].jpeg, &d, &why)) fail_msg("part %zu is no valid JPEG: %s", i, why.c_str());
        if (d.width != w || d.height != h) fail_msg("part %zu is %ux%u, configured %ux%u", i, d.width, d.height, w, h);
        if (i == 0) {
            const std::string bars = bars_seen(d);
            if (!bars.empty()) fail_msg("part 0: %s", bars.c_str());
        }
        bytes += st.parts[i].jpeg.size();
        if (st.parts[i].dequeue_ns) lat_ms.push_back(st.parts[i].received_s * 1e3 - static_cast<double>(st.parts[i].dequeue_ns) * 1e-6);
        if (st.parts[i].capture_ns) stamp_ms.push_back(st.parts[i].received_s * 1e3 - static_cast<double>(st.parts[i].capture_ns) * 1e-6);
    }
    const std::size_t n = st.parts.size();
    const double rate = n > 1 ? static_cast<double>(n - 1) / (st.parts.back().received_s - st.parts.front().received_s) : 0;
    std::sort(lat_ms.begin(), lat_ms.end());
    std::sort(stamp_ms.begin(), stamp_ms.end());
    std::printf("camera_size: %ux%u\ncamera_fps_cap: %d\ncamera_span_s: %.1f\ncamera_frames: %zu\ncamera_fps: %.2f\n"
                "camera_bytes_per_frame: %zu\ncamera_first_frame_s: %.2f\n",
                w, h, fps, span, n, rate, n ? bytes / n : 0, n ? st.parts.front().received_s - st.first_byte_s : 0.0);
    if (!lat_ms.empty())
        std::printf("camera_latency_ms_p50: %.1f\ncamera_latency_ms_max: %.1f\n", lat_ms[lat_ms.size() / 2], lat_ms.back());
    // vivid stamps a frame on its nominal schedule (stream start + sequence x period), not when it
    // filled it: this figure is no latency under vivid, it is for a real camera's stamps
    if (!stamp_ms.empty()) std::printf("camera_driver_stamp_to_receipt_ms_p50: %.1f\n", stamp_ms[stamp_ms.size() / 2]);
    if (n < 3) fail_msg("%zu frames in %.1f s: the stream did not flow", n, span);
    assert_int_equal(lat_ms.size(), n);    // every part carries its dequeue stamp
    assert_int_equal(stamp_ms.size(), n);  // and vivid stamps CLOCK_MONOTONIC: its capture stamp too
    // the cap holds (the server's 10 % slack on the gap between frames, and one frame's rounding)
    if (rate > fps * 1.12 + 0.5) fail_msg("%.2f frames a second, above camera.fps = %d", rate, fps);
    // one fresh frame on its own: a whole JPEG of the configured size
    const Stream one = fetch(port, "/snapshot.jpg", 10);
    assert_non_null(std::strstr(one.head.c_str(), "HTTP/1.1 200 OK"));
    assert_non_null(std::strstr(one.head.c_str(), "Content-Type: image/jpeg"));
    Decoded d;
    const std::size_t body = one.head.find("\r\n\r\n");
    if (!decode_jpeg(std::string_view(one.head).substr(body + 4), &d, &why)) fail_msg("snapshot: %s", why.c_str());
    if (d.width != w || d.height != h) fail_msg("snapshot is %ux%u, configured %ux%u", d.width, d.height, w, h);
    stop_children(nullptr);
}

static void missing_device_answers_503(void**) {
    NEED_VIVID(dev);
    std::string why;
    const int port = start_camera({"--device", "/dev/video-teleop-none", "--listen", "127.0.0.1:0"}, "/tmp/rt-camera-missing.log", &why);
    if (port <= 0) fail_msg("%s", why.c_str());
    Stream st;
    assert_true(teleop::test::wait_until([&] {
        st = fetch(port, "/stream", 5);
        return st.head.find("/dev/video-teleop-none: open") != std::string::npos;
    }, 20));
    assert_non_null(std::strstr(st.head.c_str(), "HTTP/1.1 503"));
    assert_non_null(std::strstr(st.head.c_str(), "\"error\":\"no camera: /dev/video-teleop-none: open: No such file or directory\""));
    stop_children(nullptr);
}

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test(vivid_offers_no_mjpeg),
        cmocka_unit_test_teardown(vivid_stream_is_jpeg_at_the_configured_size, stop_children),
        cmocka_unit_test_teardown(missing_device_answers_503, stop_children),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
