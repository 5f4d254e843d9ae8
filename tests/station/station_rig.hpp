// For the station suites: a teleopd pair (or a master alone) on loopback with ephemeral ports,
// teleop-station on an ephemeral port in front of it, and a plain socket client that speaks just
// enough HTTP and WebSocket to test the server from outside (the server's parsing is Beast's).
// Readiness by handshake or polling with generous bounds, never by sleeping.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ipc/telemetry_reader.hpp"
#include "tests/support/wait.hpp"
#include "tests/system/sys_files.hpp"
#include "tools/common/child.hpp"
#include "tests/support/ports.hpp"

namespace station_test {

using sys_test::Scratch;
using teleop::tools::Child;

// The processes a test started, stopped by the teardown (a failed assertion longjmps past destructors).
inline std::vector<pid_t>& children() {
    static std::vector<pid_t> c;
    return c;
}
inline Child start(const Scratch& s, const std::string& name, const std::vector<std::string>& argv, std::string* err) {
    Child c = teleop::tools::spawn(name, argv, s.dir + "/" + name + ".log", err);
    if (c.pid > 0) children().push_back(c.pid);
    return c;
}
inline int stop_all(void**) {
    for (auto it = children().rbegin(); it != children().rend(); ++it) {
        Child c;
        c.pid = *it;
        if (waitpid(c.pid, nullptr, WNOHANG) != 0) continue;  // reaped already
        teleop::tools::signal(c, SIGINT);
        if (!teleop::tools::wait_for(c, 10)) teleop::tools::signal(c, SIGKILL), teleop::tools::wait_for(c, 5);
    }
    children().clear();
    return 0;
}

struct Rig {
    std::string seg_m, seg_s, why;
    int http_port = -1;
};

// The newest sample of the master's 1 kHz channel satisfies want (polled, bounded by bound_s).
template <class Want>
bool master_shows(const std::string& segment, Want want, double bound_s = 30) {
    auto r = teleop::ipc::SegmentReader::open(segment);
    if (!teleop::test::wait_until([&] { return static_cast<bool>(r = teleop::ipc::SegmentReader::open(segment)); }, 20)) return false;
    auto c = r.value().cursor("master");
    if (!c) return false;
    const auto* spec = &c.value().spec();
    std::vector<std::byte> buf(spec->effective_sample_bytes()), last(buf.size());
    return teleop::test::wait_until([&] {
        bool got = false;
        while (c.value().next(buf.data()) == teleop::ipc::ChannelCursor::Poll::sample) last = buf, got = true;
        return got && want([&](const char* field) { return teleop::ipc::field_value(*spec->find(field), last.data()); });
    }, bound_s);
}

// Starts the master box (its config written by start_rig); false and rig.why if it did not come up.
inline bool start_master(const Scratch& s, Rig& rig) {
    std::string err;
    Child master = start(s, "master", {sys_test::bin("teleopd"), "--config", s.dir + "/master.toml", "--duration", "600"}, &err);
    if (master.pid < 0 || !teleop::tools::wait_for_segment(rig.seg_m, 30, master)) return rig.why = "master did not start: " + err + s.read("master.log"), false;
    return true;
}

inline void start_station(const Scratch& s, const std::vector<std::string>& args, Rig& rig);

// Starts the boxes (the slave only if slave_emulation is not null; the master later, by
// start_master, if master_now is false) and the station.
inline Rig start_rig(const Scratch& s, const std::string& tag, const std::string& master_emulation, const char* slave_emulation,
                     const std::vector<std::string>& station_args = {}, bool master_now = true) {
    Rig rig;
    rig.seg_m = "st-m-" + tag, rig.seg_s = "st-s-" + tag;
    const std::vector<std::uint16_t> p = teleop::test::free_udp_ports(2);
    if (p.empty()) return rig.why = "no free UDP ports", rig;
    const int pm = p[0], ps = p[1];
    std::string err;
    if (slave_emulation) {
        const std::string sc = s.write("slave.toml", sys_test::box_config("slave", "127.0.0.1", ps, "127.0.0.1", pm, rig.seg_s, slave_emulation));
        Child slave = start(s, "slave", {sys_test::bin("teleopd"), "--config", sc, "--duration", "600"}, &err);
        if (slave.pid < 0 || !teleop::tools::wait_for_segment(rig.seg_s, 30, slave)) return rig.why = "slave did not start: " + err + s.read("slave.log"), rig;
    }
    const std::string mc = s.write("master.toml", sys_test::box_config("master", "127.0.0.1", pm, "127.0.0.1", ps, rig.seg_m, master_emulation));
    if (master_now && !start_master(s, rig)) return rig;
    std::vector<std::string> argv{"--master", rig.seg_m, "--slave", slave_emulation ? rig.seg_s : "-", "--config", mc};
    argv.insert(argv.end(), station_args.begin(), station_args.end());
    start_station(s, argv, rig);
    return rig;
}

// Starts teleop-station (its sessions in s.dir/sessions) with `args` after the test's defaults;
// rig.http_port once it printed its port, or rig.why.
inline void start_station(const Scratch& s, const std::vector<std::string>& args, Rig& rig) {
    std::string err;
    std::vector<std::string> argv{sys_test::bin("teleop-station"), "--listen", "127.0.0.1:0", "--sessions", s.dir + "/sessions",
                                  "--git-rev", "test-revision"};
    argv.insert(argv.end(), args.begin(), args.end());
    Child station = start(s, "station", argv, &err);
    if (station.pid < 0) return void(rig.why = "station did not start: " + err);
    // ready when it printed its port (it prints after binding)
    const std::string marker = "listening on http://127.0.0.1:";
    teleop::test::wait_until([&] { return s.read("station.log").find(marker) != std::string::npos || waitpid(station.pid, nullptr, WNOHANG) != 0; }, 30);
    const std::string log = s.read("station.log");
    const std::size_t at = log.find(marker);
    if (at == std::string::npos) return void(rig.why = "station printed no port:\n" + log);
    rig.http_port = std::atoi(log.c_str() + at + marker.size());
}

// ---- a plain socket client ----------------------------------------------------------------------

inline int connect_tcp(int port, int rcvbuf = 0) {
    const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) return -1;
    if (rcvbuf > 0) setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return close(fd), -1;
    return fd;
}

inline bool send_all(int fd, const std::string& b) {
    std::size_t done = 0;
    while (done < b.size()) {
        const ssize_t n = send(fd, b.data() + done, b.size() - done, MSG_NOSIGNAL);
        if (n <= 0) return false;
        done += static_cast<std::size_t>(n);
    }
    return true;
}

// Reads into `in` until `enough(in)` or the peer closes or bound_s passes; false unless enough.
// `enough` may consume what it recognises (Ws::next_text takes one message out of `in`), so it is
// never asked again once it said yes: asking again took the next message and lost this one when
// an answer and a telemetry frame came in one read.
template <class Enough>
bool read_until(int fd, std::string& in, Enough enough, double bound_s = 20) {
    bool ok = false, closed = false;
    teleop::test::wait_until([&] {
        if (ok || closed) return true;
        if ((ok = enough(in))) return true;
        pollfd p{fd, POLLIN, 0};
        if (poll(&p, 1, 5) <= 0) return false;
        char buf[8192];
        const ssize_t n = recv(fd, buf, sizeof buf, 0);
        if (n <= 0) return closed = true;  // closed: nothing more will come
        in.append(buf, static_cast<std::size_t>(n));
        return ok = enough(in);
    }, bound_s);
    return ok;
}

struct HttpReply {
    int status = -1;
    std::string body;
};

// One request on a fresh connection ("Connection: close"); the raw bytes if `raw` is given.
inline HttpReply http(int port, const std::string& method, const std::string& path, const std::string& body = "", const std::string& raw = "") {
    HttpReply r;
    const int fd = connect_tcp(port);
    if (fd < 0) return r;
    const std::string req = !raw.empty() ? raw
                                         : method + " " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\nContent-Length: " +
                                               std::to_string(body.size()) + "\r\n\r\n" + body;
    std::string in;
    if (send_all(fd, req)) read_until(fd, in, [](const std::string&) { return false; }, 20);  // until the server closes
    close(fd);
    if (in.rfind("HTTP/1.1 ", 0) == 0) r.status = std::atoi(in.c_str() + 9);
    const std::size_t b = in.find("\r\n\r\n");
    if (b != std::string::npos) r.body = in.substr(b + 4);
    return r;
}

inline nlohmann::json json_of(const HttpReply& r) { return nlohmann::json::parse(r.body, nullptr, false); }

// A WebSocket client: handshake, masked text frames out, frames in (answers pings with pongs).
struct Ws {
    int fd = -1;
    std::string in;
    bool closed = false;
    Ws() = default;
    Ws(const Ws&) = delete;
    Ws& operator=(const Ws&) = delete;

    std::string handshake;  // the server's answer to the upgrade, headers included
    bool want_binary = false;  // next_text also returns binary messages (last_op says which)
    int last_op = 0;

    // `protocol`: offered in Sec-WebSocket-Protocol (e.g. foxglove.websocket.v1).
    bool open(int port, int rcvbuf = 0, const std::string& protocol = "") {
        fd = connect_tcp(port, rcvbuf);
        if (fd < 0) return false;
        const std::string req = "GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                                "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n" +
                                (protocol.empty() ? std::string() : "Sec-WebSocket-Protocol: " + protocol + "\r\n") + "\r\n";
        if (!send_all(fd, req) || !read_until(fd, in, [](const std::string& s) { return s.find("\r\n\r\n") != std::string::npos; })) return false;
        const bool ok = in.rfind("HTTP/1.1 101", 0) == 0;
        handshake = in.substr(0, in.find("\r\n\r\n") + 4);
        in.erase(0, in.find("\r\n\r\n") + 4);
        return ok;
    }
    // A frame exactly as given (opcode byte, payload), masked as a client must unless `unmasked`.
    bool send_frame(std::uint8_t first, const std::string& payload, bool unmasked = false) {
        std::string f(1, static_cast<char>(first));
        const std::uint8_t mask_bit = unmasked ? 0 : 0x80;
        if (payload.size() < 126) f += static_cast<char>(mask_bit | payload.size());
        else f += static_cast<char>(mask_bit | 126), f += static_cast<char>(payload.size() >> 8), f += static_cast<char>(payload.size() & 0xff);
        const char key[4] = {0x12, 0x34, 0x56, 0x78};
        if (!unmasked) f.append(key, 4);
        for (std::size_t i = 0; i < payload.size(); ++i) f += unmasked ? payload[i] : static_cast<char>(payload[i] ^ key[i % 4]);
        return send_all(fd, f);
    }
    bool send_text(const std::string& t) { return send_frame(0x81, t); }
    // The next text message (pings answered on the way); "" when closed or after bound_s.
    std::string next_text(double bound_s = 20) {
        std::string msg;
        read_until(fd, in, [&](std::string& buf) {
            for (;;) {
                if (buf.size() < 2) return false;
                const auto b0 = static_cast<std::uint8_t>(buf[0]), b1 = static_cast<std::uint8_t>(buf[1]);
                std::size_t len = b1 & 0x7f, head = 2;
                if (len == 126) { if (buf.size() < 4) return false; len = (static_cast<std::uint8_t>(buf[2]) << 8) | static_cast<std::uint8_t>(buf[3]); head = 4; }
                else if (len == 127) { if (buf.size() < 10) return false; len = 0; for (int i = 0; i < 8; ++i) len = len << 8 | static_cast<std::uint8_t>(buf[2 + i]); head = 10; }
                if (buf.size() < head + len) return false;
                const std::string payload = buf.substr(head, len);
                buf.erase(0, head + len);
                const int op = b0 & 0x0f;
                if (op == 0x8) { closed = true; return true; }
                if (op == 0x9) { send_frame(0x8a, payload); continue; }
                if (op == 0x1 || (op == 0x2 && want_binary)) { msg = payload; last_op = op; return true; }
            }
        }, bound_s);
        if (msg.empty() && !closed) {  // the peer may have closed the TCP connection outright
            pollfd p{fd, POLLIN, 0};
            char c;
            if (poll(&p, 1, 0) == 1 && recv(fd, &c, 1, MSG_PEEK) == 0) closed = true;
        }
        return msg;
    }
    nlohmann::json next_json(double bound_s = 20) { return nlohmann::json::parse(next_text(bound_s), nullptr, false); }
    ~Ws() { if (fd >= 0) close(fd); }
};

}  // namespace station_test
