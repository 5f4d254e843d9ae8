#include "tools/teleop-station/http_server.hpp"

#include "tools/station/request.hpp"

#include <array>
#include <chrono>
#include <cstdio>
#include <deque>
#include <memory>

// GCC 12 flags Asio's own scheduler (scheduler.ipp, inlined here) with -Wnull-dereference; the
// warning is about Boost's code, not ours, and cannot be silenced around the include alone.
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

namespace teleop::station {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

constexpr std::size_t kHeaderLimit = 8 * 1024, kBodyLimit = 64 * 1024, kMessageLimit = 16 * 1024;
constexpr std::size_t kRepliesPerClient = 16;
constexpr int kSocketSendBuffer = 32 * 1024;  // about 20 frames; Linux doubles it  // answers waiting to be written; beyond: oldest dropped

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

// Does the client offer `protocol` in Sec-WebSocket-Protocol (a comma-separated list)?
bool offers(beast::string_view header, const std::string& protocol) {
    std::string h(header);
    for (std::size_t at = 0; at <= h.size();) {
        std::size_t end = h.find(',', at);
        if (end == std::string::npos) end = h.size();
        std::string t = h.substr(at, end - at);
        t.erase(0, t.find_first_not_of(" \t"));
        t.erase(t.find_last_not_of(" \t") + 1);
        if (t == protocol) return true;
        at = end + 1;
    }
    return false;
}

// One WebSocket client: the page's JSON frames, or (the client asked for foxglove.websocket.v1)
// Foxglove's protocol: serverInfo and advertise on connection, then per tick one binary message per
// subscription, written one at a time from the newest sample (an unsubscribe stops the next one).
class WsSession : public std::enable_shared_from_this<WsSession>, public Client {
public:
    WsSession(tcp::socket&& s, Station& st, bool foxglove) : ws_(std::move(s)), station_(st), foxglove_(foxglove) {}
    ~WsSession() override { station_.remove(this); }

    void run(http::request<http::string_body> req) {
        websocket::stream_base::timeout t{};
        t.handshake_timeout = std::chrono::seconds(10);
        t.idle_timeout = std::chrono::seconds(20);  // a peer that answers no ping for 20 s is gone
        t.keep_alive_pings = true;
        ws_.set_option(t);
        ws_.read_message_max(kMessageLimit);
        // A small kernel buffer: what a lagging browser has not taken stays in our one-frame slot
        // (replaced by newer frames), not in seconds of stale frames queued in the socket.
        beast::error_code ignored;
        ws_.next_layer().socket().set_option(net::socket_base::send_buffer_size(kSocketSendBuffer), ignored);
        ws_.set_option(websocket::stream_base::decorator([fox = foxglove_](websocket::response_type& r) {
            r.set(http::field::server, "teleop-station");
            if (fox) r.set(http::field::sec_websocket_protocol, foxglove::kSubprotocol);
        }));
        req_ = std::move(req);
        ws_.async_accept(req_, beast::bind_front_handler(&WsSession::on_accept, shared_from_this()));
    }

    void push_frame(std::shared_ptr<const std::string> frame, std::shared_ptr<const foxglove::Sample> sample) override {
        if (!open_) return;
        if (foxglove_) {
            if (subs_.active().empty()) return;
            if (sample_) ++dropped_, ++station_.stats.frames_dropped;  // the rest of the older tick: replaced
            sample_ = std::move(sample);
            sample_next_ = 0;
        } else {
            if (pending_) ++dropped_, ++station_.stats.frames_dropped;
            pending_ = std::move(frame);
        }
        write_next();
    }
    void send_text(std::string text) override {
        if (!open_) return;
        if (replies_.size() >= kRepliesPerClient) replies_.pop_front(), ++station_.stats.replies_dropped;
        replies_.push_back(std::move(text));
        write_next();
    }

private:
    void on_accept(beast::error_code ec) {
        if (ec) return;
        open_ = true;
        ++station_.stats.ws_accepted;
        station_.add(this);
        if (foxglove_) send_text(foxglove::server_info()), send_text(foxglove::advertise());
        read();
    }
    void read() { ws_.async_read(in_, beast::bind_front_handler(&WsSession::on_read, shared_from_this())); }
    void on_read(beast::error_code ec, std::size_t) {
        if (ec) return close(ec);
        if (foxglove_) {
            std::vector<std::string> answers;
            if (!ws_.got_text()) answers.push_back(foxglove::status(2, "binary client messages are not offered by this server (no clientPublish)"));
            else answers = subs_.on_text(beast::buffers_to_string(in_.data()));
            station_.stats.ws_bad_messages += answers.size();
            for (std::string& a : answers) send_text(std::move(a));
        } else if (!ws_.got_text()) {
            ++station_.stats.ws_bad_messages;
            send_text(R"({"type":"error","error":"binary messages are not understood: send JSON text"})");
        } else {
            station_.on_message(*this, beast::buffers_to_string(in_.data()));
        }
        in_.consume(in_.size());
        read();
    }
    void close(beast::error_code ec) {
        if (!open_) return;
        open_ = false;
        ++station_.stats.ws_closed;
        if (ec != websocket::error::closed && ec != net::error::eof && ec != beast::error::timeout &&
            ec != net::error::connection_reset && ec != net::error::operation_aborted)
            ++station_.stats.ws_protocol_errors;  // a malformed frame, an oversized message, ...
        station_.remove(this);
        pending_.reset(), sample_.reset(), replies_.clear();
    }
    void write_next() {
        if (writing_ || !open_) return;
        if (!replies_.empty()) {
            text_ = std::move(replies_.front());
            replies_.pop_front();
            writing_ = true;
            ws_.text(true);
            ws_.async_write(net::buffer(text_), beast::bind_front_handler(&WsSession::on_write, shared_from_this()));
        } else if (sample_) {
            // the next subscription (in id order) after the last one written for this sample
            const auto& subs = subs_.active();
            const auto it = subs.lower_bound(sample_next_);
            if (it == subs.end()) {
                sample_.reset();
                return;
            }
            sample_next_ = it->first + 1;
            const bool last = sample_next_ == 0 || std::next(it) == subs.end();
            text_ = foxglove::message_data(it->first, sample_->t_ns, sample_->payload[it->second - 1]);
            if (last) sample_.reset(), ++sent_;
            writing_ = true;
            ws_.binary(true);
            ws_.async_write(net::buffer(text_), beast::bind_front_handler(&WsSession::on_write, shared_from_this()));
        } else if (pending_) {
            frame_ = std::move(pending_);
            pending_.reset();
            ++sent_;
            tail_ = ",\"you\":{\"sent\":" + std::to_string(sent_) + ",\"dropped\":" + std::to_string(dropped_) + "}}";
            writing_ = true;
            ws_.text(true);
            const std::array<net::const_buffer, 2> b{net::buffer(*frame_), net::buffer(tail_)};
            ws_.async_write(b, beast::bind_front_handler(&WsSession::on_write, shared_from_this()));
        }
    }
    void on_write(beast::error_code ec, std::size_t) {
        writing_ = false;
        frame_.reset();
        if (ec) return close(ec);
        write_next();
    }

    websocket::stream<beast::tcp_stream> ws_;
    Station& station_;
    http::request<http::string_body> req_;
    beast::flat_buffer in_;
    std::shared_ptr<const std::string> pending_, frame_;
    std::deque<std::string> replies_;
    std::string text_, tail_;
    bool open_ = false, writing_ = false;
    const bool foxglove_;
    foxglove::Subscriptions subs_;
    std::shared_ptr<const foxglove::Sample> sample_;
    std::uint32_t sample_next_ = 0;  // the lowest subscription id of sample_ not written yet
    std::uint64_t sent_ = 0, dropped_ = 0;
};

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
            const bool fox = offers(req[http::field::sec_websocket_protocol], foxglove::kSubprotocol);
            return std::make_shared<WsSession>(stream_.release_socket(), station_, fox)->run(std::move(req));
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
