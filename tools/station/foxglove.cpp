#include "tools/station/foxglove.hpp"

#include <cmath>

#include "tools/station/request.hpp"

namespace teleop::station::foxglove {

using nlohmann::json;

namespace {

// The schemas are of the form Foxglove Studio's JSON Schema reader takes (its mcap-support
// parseJsonSchema refuses a channel with any field of a type union such as ["number", "null"], or
// an array without "items" of one type): one type per field; a value the station does not have
// (no telemetry, not yet known, not finite) is left out of the payload, never null.
json one(const char* type) { return {{"type", type}}; }
json array_of(const char* type, std::size_t n) { return {{"type", "array"}, {"items", one(type)}, {"minItems", n}, {"maxItems", n}}; }

struct ChannelInfo {
    const char* topic;
    const char* schema_name;
    json properties;
    json required;  // the fields every payload has
};

// The payloads' JSON schemas: what make_sample writes, field for field.
const std::array<ChannelInfo, kChannels>& channels() {
    static const std::array<ChannelInfo, kChannels> c = {{
        {"/teleop/forces", "teleop.Forces",
         {{"t_ns", one("number")}, {"f", array_of("number", 3)}, {"f_m", one("number")}, {"contact", array_of("boolean", 3)}},
         json::array()},
        {"/teleop/joints", "teleop.Joints",
         {{"t_ns", one("number")}, {"q", array_of("number", 3)}, {"q_spread", one("number")}, {"source", one("string")}},
         json::array({"source"})},
        {"/teleop/state", "teleop.State",
         {{"link", one("string")}, {"precontact", one("string")}, {"abort", one("string")}, {"ks_paper", one("number")},
          {"k_p_deg_per_m", one("number")}, {"mapping", one("string")}},
         json::array({"link"})},
    }};
    return c;
}

void put_le(std::string& out, std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out += static_cast<char>((v >> (8 * i)) & 0xffu);
}

json at(const json& j, const char* key) { return j.is_object() && j.contains(key) ? j[key] : json(); }

bool finite(const json& v) { return v.is_number() && std::isfinite(v.get<double>()); }
// Sets p[key] to v if v is what the schema says the field is; otherwise the field stays out.
void put_number(json& p, const char* key, const json& v) {
    if (finite(v)) p[key] = v;
}
void put_string(json& p, const char* key, const json& v) {
    if (v.is_string()) p[key] = v;
}
void put_array(json& p, const char* key, const json& v, std::size_t n, bool (*ok)(const json&)) {
    if (!v.is_array() || v.size() != n) return;
    for (const json& e : v)
        if (!ok(e)) return;
    p[key] = v;
}
bool boolean(const json& v) { return v.is_boolean(); }

}  // namespace

std::shared_ptr<const Sample> make_sample(const json& frame, std::uint64_t t_unix_ns) {
    auto s = std::make_shared<Sample>();
    s->t_ns = t_unix_ns;
    const json m = at(frame, "master"), sl = at(frame, "slave");
    json fp = json::object();
    put_number(fp, "t_ns", at(m, "t_ns"));
    put_array(fp, "f", at(m, "f"), 3, finite);
    put_number(fp, "f_m", at(m, "f_m"));
    put_array(fp, "contact", at(m, "contact"), 3, boolean);
    s->payload[forces - 1] = json_text(fp);
    // the slave's measured angles; where its telemetry is elsewhere, as the master last received them
    json jp = json::object();
    if (at(sl, "q").is_array()) {
        put_number(jp, "t_ns", at(sl, "t_ns"));
        put_array(jp, "q", at(sl, "q"), 3, finite);
        put_number(jp, "q_spread", at(sl, "q_spread"));
        jp["source"] = "slave";
    } else {
        const json sq = at(m, "slave_q");
        put_number(jp, "t_ns", at(m, "t_ns"));
        if (sq.is_array() && sq.size() == 4) {
            put_array(jp, "q", json({sq[0], sq[1], sq[2]}), 3, finite);
            put_number(jp, "q_spread", sq[3]);
        }
        jp["source"] = "master's link report";
    }
    s->payload[joints - 1] = json_text(jp);
    json sp = json::object();
    const json link = at(at(frame, "link"), "state");
    sp["link"] = link.is_string() ? link : json("unknown");
    put_string(sp, "precontact", at(m, "precontact"));
    put_string(sp, "abort", at(m, "abort"));
    put_number(sp, "ks_paper", at(m, "ks_paper"));
    put_number(sp, "k_p_deg_per_m", at(m, "k_p_deg_per_m"));
    put_string(sp, "mapping", at(frame, "mapping"));
    s->payload[state - 1] = json_text(sp);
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
        const json schema = {{"type", "object"}, {"properties", c.properties}, {"required", c.required}};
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

std::optional<std::uint32_t> Subscriptions::subscription_of(std::uint32_t channel) const {
    for (const auto& [id, ch] : subs_)
        if (ch == channel) return id;
    return std::nullopt;
}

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
            else if (const auto other = subscription_of(ch))  // the spec: one subscription per channel
                bad("channel " + std::to_string(ch) + " is subscribed already (subscription " + std::to_string(*other) + ")");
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
