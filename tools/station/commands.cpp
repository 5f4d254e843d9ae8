#include "tools/station/commands.hpp"

#include <cmath>

#include "control/precontact.hpp"
#include "ipc/command_ring.hpp"

namespace teleop::station {

using ipc::command::CommandAck;
using ipc::command::Kind;
using ipc::command::Reason;
using nlohmann::json;

namespace {

// The box a command belongs to (the box itself refuses the others, "not this box").
const char* home_box(Kind k) { return k == Kind::object ? "slave" : "master"; }

std::string number_text(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
}

}  // namespace

bool parse_command(const json& j, CommandRequest* out, std::string* why) {
    if (!j.is_object()) return *why = "a command is a JSON object, e.g. {\"command\": \"kp\", \"value\": 440}", false;
    const auto cmd = j.find("command");
    if (cmd == j.end() || !cmd->is_string()) return *why = "key \"command\" must be a string: precontact, mapping, kp, object, status", false;
    const std::string c = cmd->get<std::string>();
    CommandRequest r;
    if (c == "precontact") r.kind = Kind::precontact;
    else if (c == "status") r.kind = Kind::status;
    else if (c == "mapping") r.kind = Kind::mapping;
    else if (c == "kp") r.kind = Kind::kp;
    else if (c == "object") r.kind = Kind::object;
    else if (c == "stop") return *why = "stop is not offered by the station: use teleop-ctl stop or the box's service", false;
    else return *why = "unknown command '" + c + "' (precontact, mapping, kp, object, status)", false;
    r.box = home_box(r.kind);
    if (const auto b = j.find("box"); b != j.end()) {
        if (!b->is_string() || (*b != "master" && *b != "slave")) return *why = "key \"box\" must be \"master\" or \"slave\"", false;
        r.box = b->get<std::string>();
    }
    const auto v = j.find("value");
    if (r.kind == Kind::kp) {
        if (v == j.end() || !v->is_number() || !std::isfinite(v->get<double>())) return *why = "kp needs \"value\": a number of deg/m", false;
        r.value = v->get<double>();
        r.text = "kp " + number_text(r.value);
    } else if (r.kind == Kind::mapping) {
        if (v == j.end() || !v->is_string() || (*v != "constant" && *v != "variable")) return *why = "mapping needs \"value\": \"constant\" or \"variable\"", false;
        r.value = *v == "variable" ? ipc::command::kMappingVariable : ipc::command::kMappingConstant;
        r.text = "mapping " + v->get<std::string>();
    } else if (r.kind == Kind::object) {
        if (v == j.end() || !v->is_string() || v->get<std::string>().empty() ||
            v->get<std::string>().size() >= ipc::command::kObjectNameBytes)
            return *why = "object needs \"value\": a name of 1..31 characters", false;
        r.object = v->get<std::string>();
        r.text = "object " + r.object;
    } else {
        r.text = c;
    }
    *out = r;
    return true;
}

json ack_json(const CommandAck& a) {
    const auto reason = static_cast<Reason>(a.reason);
    json j = {{"seq", a.seq},
              {"command", ipc::kind_name(static_cast<Kind>(a.kind))},
              {"accepted", reason == Reason::accepted},
              {"reason", ipc::reason_text(reason)},
              {"box", a.box == ipc::command::kBoxMaster ? "master" : "slave"},
              {"value", a.value},
              {"t_ns", a.t_ns}};
    if (a.box == ipc::command::kBoxMaster) {
        j["mapping"] = a.variable_mapping ? "variable" : "constant";
        j["k_p_deg_per_m"] = a.k_p_deg_per_m;
        j["kp_range_deg_per_m"] = {a.kp_min_deg_per_m, a.kp_max_deg_per_m};
        j["precontact"] = control::to_string(static_cast<control::PreContactState>(a.precontact));
        if (reason == Reason::wrong_state && a.kind == static_cast<std::uint32_t>(Kind::kp))
            j["hint"] = "the variable mapping sets k_p from K_s: choose the constant mapping first";
        else if (reason == Reason::wrong_state)
            j["hint"] = "a pre-contact is running, or the link to the slave is not up";
        else if (reason == Reason::out_of_range)
            j["hint"] = "k_p must be within [" + number_text(a.kp_min_deg_per_m) + ", " + number_text(a.kp_max_deg_per_m) + "] deg/m";
    } else {
        j["placed_object"] = a.placed_object;
        j["next_object"] = a.next_object;
    }
    return j;
}

void Commands::submit(const CommandRequest& r, double now_s, Done done) {
    const std::string& segment = r.box == "master" ? segments_.master : segments_.slave;
    if (segment.empty()) return done(503, {{"error", "no " + r.box + " box configured (--" + r.box + " SEGMENT)"}});
    auto writer = ipc::CommandWriter::open(segment);
    if (!writer) return done(503, {{"error", r.box + " box: " + writer.error()}});
    auto seq = writer.value().submit(r.kind, r.value, r.object);
    if (!seq) return done(503, {{"error", r.box + " box: " + seq.error()}});
    pending_.push_back({r.box, r.text, seq.value(), now_s + timeout_s, std::move(done)});
}  // the lock goes with the writer: teleop-ctl may write next

void Commands::on_acks(const std::string& box, const std::vector<CommandAck>& acks) {
    for (const CommandAck& a : acks) {
        for (std::size_t i = 0; i < pending_.size(); ++i) {
            if (pending_[i].box != box || pending_[i].seq != a.seq) continue;
            Pending p = std::move(pending_[i]);
            pending_.erase(pending_.begin() + static_cast<std::ptrdiff_t>(i));
            json j = ack_json(a);
            j["text"] = p.text;
            p.done(a.reason == 0 ? 200 : 409, j);
            break;
        }
    }
}

void Commands::expire(double now_s) {
    for (std::size_t i = 0; i < pending_.size();) {
        if (pending_[i].deadline_s > now_s) { ++i; continue; }
        Pending p = std::move(pending_[i]);
        pending_.erase(pending_.begin() + static_cast<std::ptrdiff_t>(i));
        p.done(504, {{"error", "no acknowledgement of " + p.text + " (command " + std::to_string(p.seq) + ") from the " + p.box +
                                   " box within " + number_text(timeout_s) + " s: is its control loop running?"},
                     {"seq", p.seq}, {"text", p.text}});
    }
}

}  // namespace teleop::station
