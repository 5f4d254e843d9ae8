#include "tools/station/foxglove.hpp"

#include "tools/station/request.hpp"

namespace teleop::station::foxglove {

using nlohmann::json;

namespace {

json number_or_null() { return {{"type", {"number", "null"}}}; }
json numbers(std::size_t n) { return {{"type", "array"}, {"items", number_or_null()}, {"minItems", n}, {"maxItems", n}}; }
json nullable_string() { return {{"type", {"string", "null"}}}; }

struct ChannelInfo {
    const char* topic;
    const char* schema_name;
    json properties;
};

// The payloads' JSON schemas: what make_sample writes, field for field.
const std::array<ChannelInfo, kChannels>& channels() {
    static const std::array<ChannelInfo, kChannels> c = {{
        {"/teleop/forces", "teleop.Forces",
         {{"t_ns", number_or_null()}, {"f", numbers(3)}, {"f_m", number_or_null()}, {"contact", {{"type", {"array", "null"}}}}}},
        {"/teleop/joints", "teleop.Joints",
         {{"t_ns", number_or_null()}, {"q", numbers(3)}, {"q_spread", number_or_null()}, {"source", {{"type", "string"}}}}},
        {"/teleop/state", "teleop.State",
         {{"link", {{"type", "string"}}}, {"precontact", nullable_string()}, {"abort", nullable_string()},
          {"ks_paper", number_or_null()}, {"k_p_deg_per_m", number_or_null()}, {"mapping", nullable_string()}}},
    }};
    return c;
}

void put_le(std::string& out, std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out += static_cast<char>((v >> (8 * i)) & 0xffu);
}

json at(const json& j, const char* key) { return j.is_object() && j.contains(key) ? j[key] : json(); }

}  // namespace

std::shared_ptr<const Sample> make_sample(const json& frame, std::uint64_t t_unix_ns) {
    auto s = std::make_shared<Sample>();
    s->t_ns = t_unix_ns;
    const json m = at(frame, "master"), sl = at(frame, "slave");
    const json f = at(m, "f");
    s->payload[forces - 1] = json_text({{"t_ns", at(m, "t_ns")}, {"f", f.is_array() ? f : json({nullptr, nullptr, nullptr})},
                                        {"f_m", at(m, "f_m")}, {"contact", at(m, "contact")}});
    // the slave's measured angles; where its telemetry is elsewhere, as the master last received them
    const json q = at(sl, "q");
    json jp;
    if (q.is_array()) {
        jp = {{"t_ns", at(sl, "t_ns")}, {"q", q}, {"q_spread", at(sl, "q_spread")}, {"source", "slave"}};
    } else {
        const json sq = at(m, "slave_q");
        const bool ok = sq.is_array() && sq.size() == 4;
        jp = {{"t_ns", at(m, "t_ns")}, {"q", ok ? json({sq[0], sq[1], sq[2]}) : json({nullptr, nullptr, nullptr})},
                  {"q_spread", ok ? sq[3] : json()}, {"source", "master's link report"}};
    }
    s->payload[joints - 1] = json_text(jp);
    s->payload[state - 1] = json_text({{"link", at(at(frame, "link"), "state").is_string() ? at(at(frame, "link"), "state") : json("unknown")},
                                       {"precontact", at(m, "precontact")}, {"abort", at(m, "abort")},
                                       {"ks_paper", at(m, "ks_paper")}, {"k_p_deg_per_m", at(m, "k_p_deg_per_m")},
                                       {"mapping", at(frame, "mapping")}});
    return s;
}

std::string server_info() {
    return json_text({{"op", "serverInfo"}, {"name", "teleop-station"}, {"capabilities", json::array()},
                      {"metadata", {{"docs", "docs/station.md"}}}});
}

std::string advertise() {
    json list = json::array();
    for (std::size_t i = 0; i < kChannels; ++i) {
        const ChannelInfo& c = channels()[i];
        const json schema = {{"type", "object"}, {"properties", c.properties}};
        list.push_back({{"id", i + 1}, {"topic", c.topic}, {"encoding", "json"}, {"schemaName", c.schema_name},
                        {"schema", json_text(schema)}, {"schemaEncoding", "jsonschema"}});
    }
    return json_text({{"op", "advertise"}, {"channels", list}});
}

std::string message_data(std::uint32_t subscription, std::uint64_t t_ns, const std::string& payload) {
    std::string out;
    out.reserve(13 + payload.size());
    out += static_cast<char>(kMessageData);
    put_le(out, subscription, 4);
    put_le(out, t_ns, 8);
    return out += payload;
}

std::string status(int level, const std::string& message) { return json_text({{"op", "status"}, {"level", level}, {"message", message}}); }

std::vector<std::string> Subscriptions::on_text(const std::string& text) {
    std::vector<std::string> out;
    const auto bad = [&](const std::string& why) {
        ++bad_messages;
        out.push_back(status(2, why));
    };
    const json j = json::parse(text, nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("op") || !j["op"].is_string()) {
        bad("not a message of foxglove.websocket.v1: a JSON object with an \"op\"");
        return out;
    }
    const std::string op = j["op"];
    const auto id_of = [](const json& v, std::uint32_t* id) {
        if (!v.is_number_unsigned() || v.get<std::uint64_t>() > 0xffffffffu) return false;
        *id = v.get<std::uint32_t>();
        return true;
    };
    if (op == "subscribe") {
        if (!j.contains("subscriptions") || !j["subscriptions"].is_array()) {
            bad("subscribe needs \"subscriptions\": [{\"id\", \"channelId\"}]");
            return out;
        }
        for (const json& s : j["subscriptions"]) {
            std::uint32_t id = 0, ch = 0;
            if (!s.is_object() || !s.contains("id") || !id_of(s["id"], &id) || !s.contains("channelId") || !id_of(s["channelId"], &ch))
                bad("a subscription is {\"id\": u32, \"channelId\": u32}");
            else if (ch < 1 || ch > kChannels)
                bad("no channel " + std::to_string(ch) + " (advertised: 1.." + std::to_string(kChannels) + ")");
            else if (subs_.count(id))
                bad("subscription id " + std::to_string(id) + " is in use: unsubscribe it first");
            else
                subs_[id] = ch;
        }
        return out;
    }
    if (op == "unsubscribe") {
        if (!j.contains("subscriptionIds") || !j["subscriptionIds"].is_array()) {
            bad("unsubscribe needs \"subscriptionIds\": [u32]");
            return out;
        }
        for (const json& v : j["subscriptionIds"]) {
            std::uint32_t id = 0;
            if (!id_of(v, &id) || !subs_.erase(id)) bad("no subscription " + json_text(v) + " to unsubscribe");
        }
        return out;
    }
    bad("op '" + op + "' is not offered by this server (subscribe, unsubscribe)");
    return out;
}

}  // namespace teleop::station::foxglove
