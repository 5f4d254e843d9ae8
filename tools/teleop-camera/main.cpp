// teleop-camera: the slave box's camera as MJPEG over HTTP, for the operator page's video
// (docs/station.md "The camera"). A process of its own beside teleopd (never a thread of it, never
// the 1 kHz link): one thread captures from the V4L2 device given by path (MJPEG forwarded when the
// device offers it, else YUYV/RGB24 encoded here, tools/camera/jpeg.hpp), at most --fps frames a
// second and only while someone watches; each browser gets a thread that sends the newest whole
// frame it has not sent (a slow browser skips frames, it never queues them). Without a device, or
// when the device fails, the stream answers 503 "no camera: WHY". Requests are parsed by Beast.
#include <sched.h>
#include <sys/resource.h>
#include <time.h>

#include <cerrno>
#include <cstring>

#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>
#include <thread>
#include <utility>  // std::exchange, which Boost.Asio 1.81's awaitable.hpp uses without including it

// As in tools/teleop-station/http_server.cpp: g++ 12 -O2 flags Asio's scheduler (its code, not
// ours) as a potential null dereference, and it cannot be silenced around the include alone.
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "rt/config/config.hpp"
#include "rt/version.hpp"
#include "tools/camera/jpeg.hpp"
#include "tools/camera/mjpeg.hpp"
#include "tools/camera/v4l2_capture.hpp"

namespace net = boost::asio;
namespace http = boost::beast::http;
using tcp = net::ip::tcp;
using namespace teleop::camera;

namespace {

struct Options {
    std::string device, address = "127.0.0.1", no_device_why = "no --device given";
    unsigned port = 8081, width = 640, height = 480, fps = 15, quality = 80, nice = 10;
};

// The newest whole frame and why there is none; the capture thread writes, the clients read.
struct Latest {
    std::mutex m;
    std::condition_variable cv;
    std::string jpeg, why;
    std::uint64_t seq = 0;
    std::uint64_t t_ns = 0, dq_ns = 0;  // CLOCK_MONOTONIC: the driver's capture stamp (0 unknown), the dequeue
    int clients = 0, watching = 0;
};

std::uint64_t monotonic_ns() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<std::uint64_t>(t.tv_sec) * 1000000000ULL + static_cast<std::uint64_t>(t.tv_nsec);
}

void set_why(Latest& l, const std::string& why) {
    std::lock_guard<std::mutex> g(l.m);
    l.why = why;
    l.jpeg.clear();
    l.cv.notify_all();
}

void capture(Latest& l, const Options& o) {
    const std::uint64_t min_gap_ns = 1000000000ULL / o.fps;
    JpegEncoder encoder;
    std::string jpeg, logged;
    for (;;) {
        V4l2Capture cam;
        std::string why;
        if (cam.open(o.device, o.width, o.height, o.fps, &why)) {
            const CaptureFormat& f = cam.format();
            std::printf("teleop-camera: %s: %s %ux%u, device at %.3g fps, served at most %u fps%s\n", o.device.c_str(), f.name.c_str(),
                        f.width, f.height, f.device_fps, o.fps, f.compressed ? " (forwarded)" : (", encoded here at JPEG quality " + std::to_string(o.quality)).c_str());
            std::fflush(stdout);
            logged.clear();
            set_why(l, "");
            std::uint64_t last = 0;
            CapturedFrame fr;
            while (cam.dequeue(&fr, 2000, &why)) {
                const std::uint64_t dequeued = monotonic_ns();
                const std::uint64_t t = fr.t_ns != 0 ? fr.t_ns : dequeued;
                bool wanted;
                {
                    std::lock_guard<std::mutex> g(l.m);
                    wanted = l.watching > 0;
                }
                // a frame is worked on only while someone watches, and at most --fps a second (the
                // 10 % slack keeps a device at exactly --fps from losing every other frame to jitter)
                if (wanted && (last == 0 || t - last >= min_gap_ns - min_gap_ns / 10)) {
                    bool ok;
                    std::size_t n = 0;
                    if (f.compressed) {
                        const std::string_view d(reinterpret_cast<const char*>(fr.data), fr.size);
                        ok = whole_jpeg(d, &n);  // cut short by the device: not sent
                        if (ok) jpeg.assign(d.substr(0, n));
                    } else {
                        std::string err;
                        ok = encoder.encode({fr.data, fr.size, f.width, f.height, f.stride, f.raw}, static_cast<int>(o.quality), &jpeg, &err);
                        if (!ok && err != logged) std::fprintf(stderr, "teleop-camera: %s: frame %u not encoded: %s\n", o.device.c_str(), fr.sequence, (logged = err).c_str());
                    }
                    if (ok) {
                        last = t;
                        std::lock_guard<std::mutex> g(l.m);
                        l.jpeg.swap(jpeg);
                        l.t_ns = fr.t_ns;
                        l.dq_ns = dequeued;
                        ++l.seq;
                        l.cv.notify_all();
                    }
                }
                if (!cam.requeue(&why)) break;
            }
        }
        if (why != logged) std::fprintf(stderr, "teleop-camera: %s\n", (logged = why).c_str());
        set_why(l, why);
        std::this_thread::sleep_for(std::chrono::seconds(1));  // a device unplugged: looked for again
    }
}

std::string frame_answer(const std::string& jpeg) {
    return "HTTP/1.1 200 OK\r\nServer: teleop-camera\r\nConnection: close\r\nContent-Type: image/jpeg\r\nContent-Length: " +
           std::to_string(jpeg.size()) + "\r\n\r\n" + jpeg;
}

void serve_client(tcp::socket s, Latest& l) {
    boost::system::error_code ec;
    boost::beast::flat_buffer buf;
    http::request_parser<http::empty_body> parser;
    parser.header_limit(8192);
    http::read(s, buf, parser, ec);
    if (ec) return;
    const std::string target(parser.get().target());
    const auto send = [&](const std::string& bytes) { return net::write(s, net::buffer(bytes), ec), !ec; };
    if (parser.get().method() != http::verb::get || (target != "/" && target != "/stream" && target != "/snapshot.jpg")) {
        const std::string body = "{\"error\":\"no such page: GET /stream (MJPEG) or /snapshot.jpg\"}";
        send("HTTP/1.1 404 Not Found\r\nConnection: close\r\nContent-Type: application/json\r\nContent-Length: " +
             std::to_string(body.size()) + "\r\n\r\n" + body);
        return;
    }
    std::unique_lock<std::mutex> lk(l.m);
    if (!l.why.empty()) {
        const std::string a = no_camera_answer(l.why);
        lk.unlock();
        send(a);
        return;
    }
    // Frames are made only while someone watches: wait (bounded) for one newer than any before.
    ++l.watching;
    struct Unwatch {
        std::unique_lock<std::mutex>& lk;
        Latest& l;
        ~Unwatch() { if (!lk.owns_lock()) lk.lock(); --l.watching; }
    } unwatch{lk, l};
    std::uint64_t sent = l.seq;
    bool streaming = false;
    for (;;) {
        l.cv.wait_for(lk, std::chrono::seconds(3), [&] { return l.seq != sent || !l.why.empty(); });
        if (!l.why.empty() || l.seq == sent) {
            if (streaming) return;  // the camera went away: the browser's <img> shows the error
            const std::string a = no_camera_answer(!l.why.empty() ? l.why : "no frame from the device within 3 s");
            lk.unlock();
            send(a);
            return;
        }
        sent = l.seq;
        if (target == "/snapshot.jpg") {
            const std::string a = frame_answer(l.jpeg);
            lk.unlock();
            send(a);
            return;
        }
        const std::string p = part(l.jpeg, kBoundary, l.t_ns, l.dq_ns);
        lk.unlock();
        if (!streaming && !send(stream_head())) return;
        streaming = true;
        if (!send(p)) return;  // the browser went away
        lk.lock();
    }
}

const char* const kUsage =
    "usage: teleop-camera [--config FILE] [--device /dev/videoN] [--listen ADDR:PORT] [--allow-remote] [--size WxH] [--fps N] [--quality Q]\n"
    "  --config FILE     a box config: its [camera] table (docs/config.md); the options below override it\n"
    "  --device PATH     the V4L2 capture device (default: none, the stream answers 503 no camera)\n"
    "  --listen A:P      where to serve (default 127.0.0.1:8081; port 0: the kernel picks one)\n"
    "  --allow-remote    permit an address other than loopback (a config's camera.bind permits its own)\n"
    "  --size WxH        the frame size asked of the device, exactly (default 640x480)\n"
    "  --fps N           at most N frames a second to a browser, 1..60 (default 15)\n"
    "  --quality Q       JPEG quality 1..100 for a device without MJPEG, encoded here (default 80)\n"
    "  --nice N          run SCHED_BATCH at nice N, 0..19 (default 10): the box's loops' CPU first\n"
    "GET /stream (MJPEG, also /), /snapshot.jpg; 503 {\"error\": \"no camera: WHY\"} without a frame\n";

[[noreturn]] void bad_usage(const std::string& why) {
    std::fprintf(stderr, "teleop-camera: %s\n%s", why.c_str(), kUsage);
    std::exit(64);
}

unsigned number(const std::string& opt, const std::string& v, unsigned lo, unsigned hi) {
    char* end = nullptr;
    const unsigned long n = std::strtoul(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || n < lo || n > hi) bad_usage(opt + " wants " + std::to_string(lo) + ".." + std::to_string(hi) + ", got '" + v + "'");
    return static_cast<unsigned>(n);
}

}  // namespace

int main(int argc, char** argv) {
    if (teleop::answered_version(argc, argv, "teleop-camera")) return 0;
    Options o;
    bool allow_remote = false, remote_by_config = false;
    constexpr int kMaxClients = 8;
    // --config first, wherever it is: the other options override its [camera] table
    for (int i = 1; i + 1 < argc; ++i) {
        if (std::string(argv[i]) != "--config") continue;
        teleop::config::TeleopConfig c;
        std::string err;
        if (!teleop::config::load_config(argv[i + 1], &c, &err)) return std::fprintf(stderr, "teleop-camera: %s\n", err.c_str()), 64;
        o.device = c.camera.device, o.address = c.camera.bind, o.port = c.camera.port;
        o.width = c.camera.width, o.height = c.camera.height, o.fps = c.camera.fps, o.quality = c.camera.jpeg_quality;
        o.no_device_why = std::string("no camera.device in ") + argv[i + 1];
        remote_by_config = true;  // the file names the address on purpose
    }
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const auto value = [&]() -> std::string {
            if (i + 1 >= argc) bad_usage(a + " needs a value");
            return argv[++i];
        };
        if (a == "--config") value();
        else if (a == "--device") o.device = value();
        else if (a == "--allow-remote") allow_remote = true;
        else if (a == "--listen") {
            const std::string v = value();
            const std::size_t c = v.rfind(':');
            if (c == std::string::npos || c == 0) bad_usage("--listen wants ADDR:PORT");
            o.address = v.substr(0, c);
            o.port = number("--listen's port", v.substr(c + 1), 0, 65535);
            remote_by_config = false;
        } else if (a == "--size") {
            const std::string v = value();
            const std::size_t x = v.find('x');
            if (x == std::string::npos) bad_usage("--size wants WxH, e.g. 640x480");
            o.width = number("--size's width", v.substr(0, x), 16, 4096);
            o.height = number("--size's height", v.substr(x + 1), 16, 4096);
        } else if (a == "--fps") {
            o.fps = number("--fps", value(), 1, 60);
        } else if (a == "--quality") {
            o.quality = number("--quality", value(), 1, 100);
        } else if (a == "--nice") {
            o.nice = number("--nice", value(), 0, 19);
        } else if (a == "--help") {
            std::printf("%s", kUsage);
            return 0;
        } else {
            bad_usage("unknown option '" + a + "'");
        }
    }
    boost::system::error_code ec;
    const net::ip::address addr = net::ip::make_address(o.address, ec);
    if (ec) bad_usage("--listen: not an address: " + o.address);
    if (!addr.is_loopback() && !allow_remote && !remote_by_config)
        bad_usage("--listen " + o.address + " is not loopback: add --allow-remote (the station's page reads it)");
    // Out of the loops' way, as teleop-station does: where they cannot run SCHED_FIFO, a JPEG
    // encoding never preempts them.
    const sched_param batch{};
    if (sched_setscheduler(0, SCHED_BATCH, &batch) != 0) std::fprintf(stderr, "teleop-camera: warning: SCHED_BATCH: %s\n", std::strerror(errno));
    if (setpriority(PRIO_PROCESS, 0, static_cast<int>(o.nice)) != 0)
        std::fprintf(stderr, "teleop-camera: warning: nice %u: %s\n", o.nice, std::strerror(errno));
    std::signal(SIGPIPE, SIG_IGN);
    net::io_context io;
    tcp::acceptor acc(io);
    const tcp::endpoint ep(addr, static_cast<unsigned short>(o.port));
    acc.open(ep.protocol(), ec);
    if (!ec) acc.set_option(net::socket_base::reuse_address(true), ec);
    if (!ec) acc.bind(ep, ec);
    if (!ec) acc.listen(net::socket_base::max_listen_connections, ec);
    if (ec) return std::fprintf(stderr, "teleop-camera: %s:%u: %s\n", o.address.c_str(), o.port, ec.message().c_str()), 1;
    Latest latest;
    if (o.device.empty()) latest.why = o.no_device_why;
    else latest.why = o.device + ": not opened yet";
    std::printf("teleop-camera: listening on http://%s:%u/stream (%s)\n", o.address.c_str(), acc.local_endpoint().port(),
                o.device.empty() ? "no camera" : o.device.c_str());
    std::fflush(stdout);
    if (!o.device.empty()) std::thread(capture, std::ref(latest), std::cref(o)).detach();
    for (;;) {
        tcp::socket s(io);
        acc.accept(s, ec);
        if (ec) continue;
        {
            std::lock_guard<std::mutex> g(latest.m);
            if (latest.clients >= kMaxClients) {
                net::write(s, net::buffer(std::string("HTTP/1.1 503 Service Unavailable\r\nConnection: close\r\nContent-Length: 0\r\n\r\n")), ec);
                continue;
            }
            ++latest.clients;
        }
        std::thread([s = std::move(s), &latest]() mutable {
            serve_client(std::move(s), latest);
            std::lock_guard<std::mutex> g(latest.m);
            --latest.clients;
        }).detach();
    }
}
