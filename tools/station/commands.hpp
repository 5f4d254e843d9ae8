// The station's side of the command channel (docs/commands.md): a command from a page, checked,
// published on the box's ring, and answered when the box's acknowledgement shows up in its
// telemetry. The channel's lock is taken per command and released at once, so teleop-ctl can be
// used beside the station.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ipc/command_layout.hpp"

namespace teleop::station {

struct CommandRequest {
    std::string box;  // "master" or "slave"
    ipc::command::Kind kind = ipc::command::Kind::none;
    double value = 0.0;
    std::string object;
    std::string text;  // as the page asked, e.g. "kp 440"
};

// From {"box": "master", "command": "kp", "value": 440} (or "mapping": "constant"/"variable",
// "object": NAME); false and *why saying which key is wrong.
bool parse_command(const nlohmann::json& j, CommandRequest* out, std::string* why);

// An acknowledgement (or the station's own refusal) as the pages and the sidecar show it.
nlohmann::json ack_json(const ipc::command::CommandAck& a);

class Commands {
public:
    using Done = std::function<void(int http_status, nlohmann::json answer)>;
    struct Segments {
        std::string master, slave;
    };
    explicit Commands(Segments s) : segments_(std::move(s)) {}

    // Publishes the command; `done` runs once: with the acknowledgement (200 accepted, 409
    // refused), or 503 (no box, channel busy), 504 (no acknowledgement within timeout_s).
    void submit(const CommandRequest& r, double now_s, Done done);
    // Matches acknowledgements read from a box's telemetry to what is waiting.
    void on_acks(const std::string& box, const std::vector<ipc::command::CommandAck>& acks);
    // Answers what waited too long.
    void expire(double now_s);
    std::size_t waiting() const { return pending_.size(); }

    double timeout_s = 2.0;

private:
    struct Pending {
        std::string box, text;
        std::uint64_t seq;
        double deadline_s;
        Done done;
    };
    Segments segments_;
    std::vector<Pending> pending_;
};

}  // namespace teleop::station
