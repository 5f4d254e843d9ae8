// The station's core, independent of HTTP: what the routes answer, what a WebSocket message does,
// and the sampling tick (the newest telemetry of both boxes, once per frame, as one JSON frame for
// every client). Runs on the server's one thread: nothing here needs a lock.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "tools/experiment/procedure.hpp"
#include "tools/station/assets.hpp"
#include "tools/station/box_view.hpp"
#include "tools/station/commands.hpp"
#include "tools/station/foxglove.hpp"
#include "tools/station/session.hpp"

namespace teleop::station {

struct Answer {
    unsigned status = 200;
    std::string content_type = "application/json";
    std::string body;
};
using Reply = std::function<void(Answer)>;
// Every API answer's body is JSON; an error's is {"error": message}.
Answer json_answer(unsigned status, const nlohmann::json& j);
Answer error_answer(unsigned status, const std::string& message);

// A connected WebSocket, as the station sees it (http_server.cpp implements it).
class Client {
public:
    virtual ~Client() = default;
    // The newest frame (the page's JSON, and the same tick for a Foxglove client): replaces one not
    // yet sent (counted as dropped), never queues.
    virtual void push_frame(std::shared_ptr<const std::string> frame, std::shared_ptr<const foxglove::Sample> sample) = 0;
    // An answer to this client's message (bounded; the oldest is dropped beyond the bound).
    virtual void send_text(std::string text) = 0;
};

struct Stats {
    std::uint64_t button_answers = 0, button_presses_ignored = 0;
    std::uint64_t frames = 0, http_requests = 0, http_errors = 0, ws_accepted = 0, ws_closed = 0, ws_bad_messages = 0,
                  ws_protocol_errors = 0, frames_dropped = 0, replies_dropped = 0, refused_clients = 0,
                  foreign_requests = 0;  // refused by Host or Origin (docs/security.md)
    nlohmann::json to_json() const;
};

struct StationOptions {
    std::string master = "master", slave = "slave";  // telemetry segment names ("" = none)
    std::string www, sessions_dir = "sessions", camera_url;
    double rate_hz = 30.0;
    SessionContext context;
    experiment::ProcedureConfig procedure;
    std::size_t max_clients = 64;
    // Exp. 1's answers: from the page's buttons, or from the Falcon's grip buttons (a press, an
    // edge: button first_button = "first", second_button = "second"; 1..4 as the master's
    // `buttons` telemetry numbers them), the page's answer then refused for Exp. 1.
    bool answers_from_buttons = false;
    int first_button = 1, second_button = 2;
};

class Station {
public:
    Station(StationOptions o, Assets assets);

    void handle(const std::string& method, const std::string& path, const std::string& body, Reply reply);
    void on_message(Client& c, const std::string& text);
    void add(Client* c) { clients_.insert(c); }
    void remove(Client* c) { clients_.erase(c); }
    bool full() const { return clients_.size() >= options_.max_clients; }

    // One sampling tick: poll both boxes, match acknowledgements, push the frame to every client.
    void tick(double now_s);

    Stats stats;
    const StationOptions& options() const { return options_; }

private:
    nlohmann::json frame_json() const;
    nlohmann::json config_json() const;
    void command(const nlohmann::json& j, std::function<void(int, nlohmann::json)> done);
    void session_route(const std::string& path, const std::string& body, Reply& reply);
    void record_acks(const std::string& box, const std::vector<ipc::command::CommandAck>& acks);
    bool open_session(const nlohmann::json& params, std::string* why);
    void procedure_route(const std::string& path, const nlohmann::json& j, Reply& reply, bool from_buttons = false);
    void button_answer(std::uint32_t pressed);  // Exp. 1's answer from the grip buttons, if one is asked
    void present();  // sets the rig for the procedure's current presentation
    nlohmann::json procedure_json() const;

    StationOptions options_;
    Assets assets_;
    BoxView master_, slave_;
    Commands commands_;
    std::optional<Session> session_;
    std::optional<experiment::Procedure> procedure_;  // none in a manual session
    // What the station commanded in this session (commands only what changes) and what the
    // current presentation's commands were answered (shown on the experimenter's page).
    std::string commanded_mapping_;
    double commanded_kp_ = 0.0;
    nlohmann::json rig_ = nlohmann::json::array();
    std::int64_t trial_start_ns_ = 0;
    std::uint64_t present_gen_ = 0;
    std::set<Client*> clients_;
    std::shared_ptr<const std::string> last_frame_;
    double now_s_ = 0.0;
    bool asked_status_ = false;
};

double monotonic_s();

}  // namespace teleop::station
