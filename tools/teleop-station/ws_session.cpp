#include "tools/teleop-station/ws_session.hpp"

#include <array>
#include <chrono>
#include <deque>
#include <memory>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include "tools/station/foxglove.hpp"

namespace teleop::station {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

constexpr std::size_t kMessageLimit = 16 * 1024;
constexpr std::size_t kRepliesPerClient = 16;  // answers waiting to be written; beyond: oldest dropped
constexpr int kSocketSendBuffer = 32 * 1024;   // about 20 frames; Linux doubles it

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

}  // namespace

void start_ws_session(tcp::socket&& socket, Station& station, http::request<http::string_body> req) {
    const bool fox = offers(req[http::field::sec_websocket_protocol], foxglove::kSubprotocol);
    std::make_shared<WsSession>(std::move(socket), station, fox)->run(std::move(req));
}

}  // namespace teleop::station
