#include "tools/station/station.hpp"

#include <ctime>

#include "tools/station/frame_json.hpp"
#include "tools/station/request.hpp"

namespace teleop::station {

using nlohmann::json;

double monotonic_s() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

json Stats::to_json() const {
    return {{"frames", frames}, {"http_requests", http_requests}, {"http_errors", http_errors}, {"ws_accepted", ws_accepted},
            {"ws_closed", ws_closed}, {"ws_bad_messages", ws_bad_messages}, {"ws_protocol_errors", ws_protocol_errors},
            {"frames_dropped", frames_dropped}, {"replies_dropped", replies_dropped}, {"refused_clients", refused_clients}, {"foreign_requests", foreign_requests},
            {"button_answers", button_answers}, {"button_presses_ignored", button_presses_ignored}};
}

namespace {

// The paper's screen (§3.1): the bar's scale and its two marks.
constexpr double kFullScaleN = 10.0, kPreContactMaxN = 2.0, kGraspMaxN = 7.0;

}  // namespace

Answer json_answer(unsigned status, const json& j) { return {status, "application/json", json_text(j)}; }
Answer error_answer(unsigned status, const std::string& message) { return json_answer(status, {{"error", message}}); }

Station::Station(StationOptions o, Assets assets)
    : options_(std::move(o)), assets_(std::move(assets)), master_(options_.master, "master"), slave_(options_.slave, "slave"),
      commands_({options_.master, options_.slave}) {}

json Station::config_json() const {
    return {{"force_full_scale_n", kFullScaleN}, {"marks_n", {kPreContactMaxN, kGraspMaxN}},
            {"camera", options_.camera_url.empty() ? json() : json(options_.camera_url)}, {"rate_hz", options_.rate_hz},
            {"boxes", {{"master", options_.master}, {"slave", options_.slave}}}, {"version", 1},
            {"answers", options_.answers_from_buttons ? json({{"from", "buttons"}, {"first", options_.first_button}, {"second", options_.second_button}})
                                                      : json({{"from", "page"}})}};
}

json Station::frame_json() const {
    json j = {{"type", "frame"}, {"seq", stats.frames}, {"t_unix_ns", unix_ns()}, {"master", master_json(master_)},
              {"slave", slave_json(slave_)}};
    j["link"] = link_json(master_, slave_);
    // the mapping the master ran at its newest sample; a box of an older build: its last acknowledgement's
    const json& ran = j["master"].contains("mapping") ? j["master"]["mapping"] : json();
    j["mapping"] = !ran.is_null() ? ran : master_.last_ack() ? json(master_.last_ack()->variable_mapping ? "variable" : "constant") : json();
    json acks = json::object();
    if (master_.last_ack()) acks["master"] = ack_json(*master_.last_ack());
    if (slave_.last_ack()) acks["slave"] = ack_json(*slave_.last_ack());
    j["last_ack"] = acks;
    j["session"] = session_ ? json({{"dir", session_->dir()}, {"trials", session_->summary()["trials"]}, {"procedure", procedure_json()}})
                            : json();
    j["station"] = {{"clients", clients_.size()}, {"frames_dropped", stats.frames_dropped}};
    return j;
}

void Station::record_acks(const std::string& box, const std::vector<ipc::command::CommandAck>& acks) {
    commands_.on_acks(box, acks);
    if (session_)
        for (const auto& a : acks) session_->log_event({{"event", "ack"}, {"ack", ack_json(a)}});
}

void Station::tick(double now_s) {
    now_s_ = now_s;
    const bool master_was_live = master_.live();
    record_acks("master", master_.poll(now_s));
    record_acks("slave", slave_.poll(now_s));
    commands_.expire(now_s);
    if (const std::uint32_t pressed = master_.take_pressed()) button_answer(pressed);
    if (!master_was_live) asked_status_ = false;
    // The mapping is known from the box's last acknowledgement: ask once if it holds none yet.
    if (master_.live() && !master_.last_ack() && !asked_status_) {
        asked_status_ = true;
        CommandRequest status{"master", ipc::command::Kind::status, 0.0, {}, "status"};
        commands_.submit(status, now_s, [](int, json) {});
    }
    ++stats.frames;
    const json frame = frame_json();
    std::string text = json_text(frame);
    text.pop_back();  // the closing brace: each client adds its own counters (Client::push_frame)
    last_frame_ = std::make_shared<const std::string>(std::move(text));
    const auto sample = foxglove::make_sample(frame, static_cast<std::uint64_t>(unix_ns()));
    for (Client* c : clients_) c->push_frame(last_frame_, sample);
}

void Station::command(const json& j, std::function<void(int, json)> done) {
    CommandRequest r;
    std::string why;
    if (!parse_command(j, &r, &why)) return done(400, {{"error", why}});
    if (session_) session_->log_event({{"event", "command"}, {"box", r.box}, {"text", r.text}});
    Station* self = this;
    commands_.submit(r, now_s_, [self, done = std::move(done)](int status, json answer) {
        if (self->session_) self->session_->log_event({{"event", "answer"}, {"status", status}, {"answer", answer}});
        done(status, std::move(answer));
    });
}

void Station::handle(const std::string& method, const std::string& path, const std::string& body, Reply reply) {
    ++stats.http_requests;
    const Reply counted = [this, reply = std::move(reply)](Answer a) {
        if (a.status >= 400) ++stats.http_errors;
        reply(std::move(a));
    };
    const bool get = method == "GET", post = method == "POST";
    static const char* const kPosts[] = {"/api/command", "/api/session/start", "/api/session/trial", "/api/session/next",
                                         "/api/session/answer", "/api/session/end"};
    for (const char* p : kPosts)
        if (path == p) {
            if (!post) return counted(error_answer(405, path + " takes POST with a JSON body"));
            if (path == "/api/command") {
                const json j = json::parse(body, nullptr, false);
                if (j.is_discarded()) return counted(error_answer(400, "malformed JSON in the request body"));
                return command(j, [counted](int status, json a) { counted(json_answer(static_cast<unsigned>(status), a)); });
            }
            Reply r = counted;
            return session_route(path, body, r);
        }
    if (!get) return counted(error_answer(405, method + " " + path + ": only GET here"));
    if (path == "/api/state") return counted({200, "application/json", last_frame_ ? *last_frame_ + "}" : json_text(frame_json())});
    if (path == "/api/config") return counted(json_answer(200, config_json()));
    if (path == "/api/stats") return counted(json_answer(200, stats.to_json()));
    if (path == "/api/session") {
        json sj = session_ ? session_->summary() : json();
        if (session_) sj["procedure"] = procedure_json();
        return counted(json_answer(200, sj));
    }
    if (const Asset* a = assets_.find(path)) return counted({200, a->content_type, a->body});
    counted(error_answer(404, "no such page: " + path + " (pages: " + assets_.names() +
                                  "; api: /api/state, /api/config, /api/stats, /api/session, POST /api/command, "
                                  "POST /api/session/{start,next,answer,trial,end}; WebSocket: /ws)"));
}

void Station::on_message(Client& c, const std::string& text) {
    const json j = json::parse(text, nullptr, false);
    const auto bad = [&](const std::string& why) {
        ++stats.ws_bad_messages;
        c.send_text(json_text({{"type", "error"}, {"error", why}}));
    };
    if (j.is_discarded()) return bad("malformed JSON: the message is not JSON");
    if (!j.is_object() || !j.contains("type") || !j["type"].is_string())
        return bad("a message is a JSON object with a \"type\": \"command\" or \"ping\"");
    const std::string type = j["type"];
    if (type == "ping") return c.send_text(R"({"type":"pong"})");
    if (type != "command") return bad("unknown message type '" + type + "' (\"command\" or \"ping\")");
    // The client may be gone when the box answers: answers go to it only while it is registered.
    Client* who = &c;
    command(j, [this, who](int status, json a) {
        if (!clients_.count(who)) return;
        a["type"] = "answer";
        a["status"] = status;
        who->send_text(json_text(a));
    });
}

}  // namespace teleop::station
