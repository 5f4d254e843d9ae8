// teleop-camera: the slave box's camera as MJPEG over HTTP, for the operator page's video
// (docs/station.md "Camera"). A process of its own beside teleopd (never a thread of it, never the
// 1 kHz link): one thread captures from the V4L2 device given by path, each browser gets a thread
// that sends the newest whole frame when there is one it has not sent (a slow browser skips frames,
// it never queues them). Without a device, or when the device fails, the stream answers 503
// "no camera: WHY". HTTP requests are parsed by Boost.Beast.
#include <csignal>
#include <condition_variable>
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

#include "rt/version.hpp"
#include "tools/camera/mjpeg.hpp"
#include "tools/camera/v4l2_capture.hpp"

namespace net = boost::asio;
namespace http = boost::beast::http;
using tcp = net::ip::tcp;
using namespace teleop::camera;

namespace {

// The newest whole frame and why there is none; the capture thread writes, the clients read.
struct Latest {
    std::mutex m;
    std::condition_variable cv;
    std::string jpeg, why = "no --device given";
    std::uint64_t seq = 0;
    int clients = 0;
};

void capture(Latest& l, const std::string& device, std::uint32_t w, std::uint32_t h) {
    for (;;) {
        V4l2Capture cam;
        std::string why, frame;
        if (cam.open(device, w, h, &why)) {
            while (cam.next(&frame, 2000, &why)) {
                std::size_t n = 0;
                if (!whole_jpeg(frame, &n)) continue;  // cut short by the device: not sent
                std::lock_guard<std::mutex> g(l.m);
                l.jpeg.assign(frame, 0, n);
                l.why.clear();
                ++l.seq;
                l.cv.notify_all();
            }
        }
        {
            std::lock_guard<std::mutex> g(l.m);
            l.why = why;
            l.jpeg.clear();
            l.cv.notify_all();
        }
        std::this_thread::sleep_for(std::chrono::seconds(1));  // a device unplugged: looked for again
    }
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
    if (l.jpeg.empty()) {
        const std::string a = no_camera_answer(l.why);
        lk.unlock();
        send(a);
        return;
    }
    if (target == "/snapshot.jpg") {
        const std::string a = "HTTP/1.1 200 OK\r\nConnection: close\r\nContent-Type: image/jpeg\r\nContent-Length: " +
                              std::to_string(l.jpeg.size()) + "\r\n\r\n" + l.jpeg;
        lk.unlock();
        send(a);
        return;
    }
    lk.unlock();
    if (!send(stream_head())) return;
    std::uint64_t sent = 0;
    for (;;) {
        lk.lock();
        l.cv.wait_for(lk, std::chrono::seconds(5), [&] { return l.seq != sent || l.jpeg.empty(); });
        if (l.jpeg.empty()) return;  // the camera went away: the browser's <img> shows the error
        if (l.seq == sent) { lk.unlock(); continue; }
        sent = l.seq;
        const std::string p = part(l.jpeg);
        lk.unlock();
        if (!send(p)) return;  // the browser went away
    }
}

[[noreturn]] void bad_usage(const std::string& why) {
    std::fprintf(stderr, "teleop-camera: %s\nusage: teleop-camera [--device /dev/videoN] [--listen ADDR:PORT] [--allow-remote] [--size WxH]\n",
                 why.c_str());
    std::exit(64);
}

}  // namespace

int main(int argc, char** argv) {
    if (teleop::answered_version(argc, argv, "teleop-camera")) return 0;
    std::string device, address = "127.0.0.1";
    unsigned port = 8081, width = 640, height = 480;
    bool allow_remote = false;
    constexpr int kMaxClients = 8;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const auto value = [&]() -> std::string {
            if (i + 1 >= argc) bad_usage(a + " needs a value");
            return argv[++i];
        };
        if (a == "--device") device = value();
        else if (a == "--allow-remote") allow_remote = true;
        else if (a == "--listen") {
            const std::string v = value();
            const std::size_t c = v.rfind(':');
            if (c == std::string::npos || c == 0) bad_usage("--listen wants ADDR:PORT");
            address = v.substr(0, c);
            port = static_cast<unsigned>(std::strtoul(v.c_str() + c + 1, nullptr, 10));
            if (port > 65535) bad_usage("--listen: port 0..65535");
        } else if (a == "--size") {
            if (std::sscanf(value().c_str(), "%ux%u", &width, &height) != 2 || width == 0 || height == 0) bad_usage("--size wants WxH");
        } else if (a == "--help") {
            std::printf("usage: teleop-camera [--device /dev/videoN] [--listen ADDR:PORT (default 127.0.0.1:8081)] [--allow-remote] [--size WxH]\n");
            return 0;
        } else {
            bad_usage("unknown option '" + a + "'");
        }
    }
    boost::system::error_code ec;
    const net::ip::address addr = net::ip::make_address(address, ec);
    if (ec) bad_usage("--listen: not an address: " + address);
    if (!addr.is_loopback() && !allow_remote) bad_usage("--listen " + address + " is not loopback: add --allow-remote (the station's page reads it)");
    std::signal(SIGPIPE, SIG_IGN);
    net::io_context io;
    tcp::acceptor acc(io);
    const tcp::endpoint ep(addr, static_cast<unsigned short>(port));
    acc.open(ep.protocol(), ec);
    if (!ec) acc.set_option(net::socket_base::reuse_address(true), ec);
    if (!ec) acc.bind(ep, ec);
    if (!ec) acc.listen(net::socket_base::max_listen_connections, ec);
    if (ec) return std::fprintf(stderr, "teleop-camera: %s:%u: %s\n", address.c_str(), port, ec.message().c_str()), 1;
    Latest latest;
    if (!device.empty()) std::thread(capture, std::ref(latest), device, width, height).detach();
    std::printf("teleop-camera: listening on http://%s:%u/stream (%s)\n", address.c_str(), acc.local_endpoint().port(),
                device.empty() ? "no camera" : device.c_str());
    std::fflush(stdout);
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
