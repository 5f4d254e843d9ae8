#include "tools/teleop-station/http_server.hpp"

#include "tools/teleop-station/ws_session.hpp"

#include "tools/station/request.hpp"

#include <chrono>
#include <cstdio>
#include <memory>

#pragma GCC diagnostic ignored "-Wnull-dereference"  // Asio's scheduler, as in ws_session.hpp
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket/rfc6455.hpp>  // is_upgrade

namespace teleop::station {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

constexpr std::size_t kHeaderLimit = 8 * 1024, kBodyLimit = 64 * 1024;

http::response<http::string_body> make_response(const Answer& a, unsigned version, bool keep_alive) {
    http::response<http::string_body> res{static_cast<http::status>(a.status), version};
    res.set(http::field::server, "teleop-station");
    res.set(http::field::content_type, a.content_type);
    res.set(http::field::cache_control, "no-store");
    res.keep_alive(keep_alive);
    res.body() = a.body;
    res.prepare_payload();
    return res;
}

Answer error(unsigned status, const std::string& message) {
    return {status, "application/json", json_text({{"error", message}})};
}

class HttpSession : public std::enable_shared_from_this<HttpSession> {
public:
    HttpSession(tcp::socket&& s, Station& st, const ServerOptions& o) : stream_(std::move(s)), station_(st), options_(o) {}
    void run() { read(); }

private:
    void read() {
        parser_.emplace();
        parser_->header_limit(kHeaderLimit);
        parser_->body_limit(kBodyLimit);
        stream_.expires_after(std::chrono::seconds(30));
        http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
    }
    void on_read(beast::error_code ec, std::size_t) {
        if (ec == http::error::end_of_stream || ec == beast::error::timeout || ec == net::error::connection_reset) return shutdown();
        if (ec) {  // Beast's parser refused it: say why, then close (the stream is out of step)
            ++station_.stats.http_requests, ++station_.stats.http_errors;
            const unsigned status = ec == http::error::body_limit ? 413 : ec == http::error::header_limit ? 431 : 400;
            return send(make_response(error(status, "bad HTTP request: " + ec.message()), 11, false));
        }
        http::request<http::string_body> req = parser_->release();
        const auto sv = [](beast::string_view v) { return std::string_view(v.data(), v.size()); };
        const std::string path = path_of(sv(req.target()));
        const bool authorised = token_ok(sv(req.target()), sv(req[http::field::authorization]), sv(req[http::field::cookie]), options_.token);
        // another site's page in the operator's browser (docs/security.md): refused before anything else
        const std::string foreign = foreign_page(sv(req[http::field::host]), sv(req[http::field::origin]), !options_.token.empty(), options_.allowed_origins);
        if (!foreign.empty()) {
            ++station_.stats.http_requests, ++station_.stats.http_errors, ++station_.stats.foreign_requests;
            return send(make_response(error(403, foreign), req.version(), false));
        }
        if (websocket::is_upgrade(req)) {
            ++station_.stats.http_requests;
            Answer refuse;
            if (path != "/ws") refuse = error(404, "no WebSocket at " + path + ": the station's is /ws");
            else if (!authorised) refuse = error(401, "this station needs its token: ws://HOST/ws?token=...");
            else if (station_.full()) refuse = error(503, "too many clients (" + std::to_string(station_.options().max_clients) + ")");
            if (refuse.status != 200) {
                ++station_.stats.http_errors;
                if (refuse.status == 503) ++station_.stats.refused_clients;
                return send(make_response(refuse, req.version(), false));
            }
            stream_.expires_never();
            return start_ws_session(stream_.release_socket(), station_, std::move(req));
        }
        const bool api = path.rfind("/api/", 0) == 0;
        if (api && !authorised) {
            ++station_.stats.http_requests, ++station_.stats.http_errors;
            return send(make_response(error(401, "this station needs its token: ?token=... or Authorization: Bearer ..."), req.version(), false));
        }
        const unsigned version = req.version();
        const bool keep = req.keep_alive();
        const bool set_cookie = !options_.token.empty() && authorised && !api;
        const std::string method(req.method_string());
        stream_.expires_never();  // a command's answer may take up to its timeout
        station_.handle(method, path, req.body(), [self = shared_from_this(), version, keep, set_cookie, token = options_.token](Answer a) {
            auto res = make_response(a, version, keep);
            if (set_cookie) res.set(http::field::set_cookie, "station_token=" + token + "; Path=/; SameSite=Strict; HttpOnly");
            self->send(std::move(res));
        });
    }
    void send(http::response<http::string_body> res) {
        auto sp = std::make_shared<http::response<http::string_body>>(std::move(res));
        stream_.expires_after(std::chrono::seconds(30));
        http::async_write(stream_, *sp, [self = shared_from_this(), sp](beast::error_code ec, std::size_t) {
            if (ec || sp->need_eof()) return self->shutdown();
            self->read();
        });
    }
    void shutdown() {
        beast::error_code ignored;
        stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
    }

    beast::tcp_stream stream_;
    Station& station_;
    const ServerOptions& options_;
    beast::flat_buffer buffer_;
    std::optional<http::request_parser<http::string_body>> parser_;
};

void accept(tcp::acceptor& acceptor, Station& station, const ServerOptions& o) {
    acceptor.async_accept([&acceptor, &station, &o](beast::error_code ec, tcp::socket s) {
        if (!ec) std::make_shared<HttpSession>(std::move(s), station, o)->run();
        if (ec != net::error::operation_aborted) accept(acceptor, station, o);
    });
}

void tick(net::steady_timer& timer, Station& station, std::chrono::steady_clock::duration period) {
    timer.expires_at(timer.expiry() + period);
    timer.async_wait([&timer, &station, period](beast::error_code ec) {
        if (ec) return;
        // a stalled process resumes at the next period, not with a burst of catch-up ticks
        if (timer.expiry() + period < std::chrono::steady_clock::now()) timer.expires_at(std::chrono::steady_clock::now());
        station.tick(monotonic_s());
        tick(timer, station, period);
    });
}

}  // namespace

int serve(Station& station, const ServerOptions& o) {
    net::io_context io{1};
    beast::error_code ec;
    const auto address = net::ip::make_address(o.address, ec);
    if (ec) return std::fprintf(stderr, "teleop-station: --listen %s: not an IP address\n", o.address.c_str()), 64;
    tcp::acceptor acceptor(io);
    const tcp::endpoint ep{address, o.port};
    if (acceptor.open(ep.protocol(), ec), ec) return std::fprintf(stderr, "teleop-station: socket: %s\n", ec.message().c_str()), 1;
    acceptor.set_option(net::socket_base::reuse_address(true), ec);
    if (acceptor.bind(ep, ec), ec || (acceptor.listen(net::socket_base::max_listen_connections, ec), ec))
        return std::fprintf(stderr, "teleop-station: cannot listen on %s:%u: %s\n", o.address.c_str(), o.port, ec.message().c_str()), 1;
    // The signals are ours before the port is announced: a SIGINT sent as soon as a caller read
    // the port is never lost (ignored when SIGINT was inherited ignored, e.g. a background job).
    net::signal_set signals(io, SIGINT, SIGTERM);
    signals.async_wait([&](beast::error_code, int) { io.stop(); });
    std::printf("teleop-station: listening on http://%s:%u/\n", o.address.c_str(), acceptor.local_endpoint().port());
    std::fflush(stdout);

    accept(acceptor, station, o);
    net::steady_timer timer(io, std::chrono::steady_clock::now());
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / station.options().rate_hz));
    station.tick(monotonic_s());
    tick(timer, station, period);
    io.run();
    std::printf("teleop-station: stopped (%s)\n", station.stats.to_json().dump().c_str());
    return 0;
}

}  // namespace teleop::station
