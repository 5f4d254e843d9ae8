// The station in Foxglove's WebSocket protocol (foxglove.websocket.v1, docs/station.md "Foxglove
// Studio"): a client offering the subprotocol gets it back, serverInfo, then the advertise of the
// channels (JSON encoding, a JSON schema each); a subscription gets binary Message Data (opcode
// 0x01, subscription id u32 LE, receive time u64 LE ns, JSON payload) with the values of the
// master's telemetry, which the test writes itself; an unsubscribe stops them; bad messages are
// answered with a status message (level 2) and the connection goes on. A client without the
// subprotocol still gets the page's frames.
#include <cstdio>
#include <cstring>
#include <map>
#include <set>

#include "ipc/telemetry_writer.hpp"
#include "tests/station/fake_master.hpp"
#include "tests/station/station_rig.hpp"
#include "tests/support/wait.hpp"
#include "tools/station/foxglove.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace station_test;
namespace foxglove_channel = teleop::station::foxglove;
using nlohmann::json;

namespace {

// A master's telemetry written by the test: the forces it publishes, known values.
struct ForceMaster : station_test::FakeMasterSegment {
    std::int64_t t = 0;
    bool open(const std::string& name) {
        teleop::ipc::Schema schema;
        schema.channel("master", 1000.0, 256)
            .field("t_ns", teleop::ipc::FieldType::i64, "ns")
            .field("f1", teleop::ipc::FieldType::f64, "N")
            .field("f2", teleop::ipc::FieldType::f64, "N")
            .field("f3", teleop::ipc::FieldType::f64, "N")
            .field("f_m", teleop::ipc::FieldType::f64, "N")
            .field("slave_q1", teleop::ipc::FieldType::f64, "rad")
            .field("slave_q2", teleop::ipc::FieldType::f64, "rad")
            .field("slave_q3", teleop::ipc::FieldType::f64, "rad")
            .field("slave_q_spread", teleop::ipc::FieldType::f64, "rad");
        return create(name, schema);
    }
    void write() {
        const double v[8] = {1.25, 2.5, 3.75, 4.5, 0.5, 0.75, 1.0, 0.25};
        unsigned char sample[72];
        t += 1000000;
        std::memcpy(sample, &t, 8);
        std::memcpy(sample + 8, v, sizeof v);
        w.write(sample);
    }
};

std::uint64_t le(const std::string& b, std::size_t at, int bytes) {
    std::uint64_t v = 0;
    for (int i = bytes - 1; i >= 0; --i) v = v << 8 | static_cast<std::uint8_t>(b[at + static_cast<std::size_t>(i)]);
    return v;
}

struct Fixture {
    Scratch s;
    ForceMaster m;
    Rig rig;
};
Fixture* g_fix = nullptr;

int setup(void**) {
    g_fix = new Fixture;
    const std::string seg = "st-fox-" + std::to_string(getpid());
    if (!g_fix->m.open(seg)) return -1;
    g_fix->m.write();
    start_station(g_fix->s, {"--master", seg, "--slave", "-", "--rate", "60"}, g_fix->rig);
    if (g_fix->rig.http_port < 0) return std::fprintf(stderr, "%s\n", g_fix->rig.why.c_str()), -1;
    return 0;
}
int teardown(void** st) {
    stop_all(st);
    delete g_fix;
    return 0;
}

// The next message (text or binary) the server sends, the master's telemetry moving on meanwhile.
std::string next(Ws& w) {
    g_fix->m.write();
    return w.next_text(20);
}
json next_json(Ws& w) {
    const std::string t = next(w);
    return w.last_op == 0x1 ? json::parse(t, nullptr, false) : json();
}
// Until a text message (binary ones before it counted per subscription id into `seen`).
json next_status(Ws& w, std::map<std::uint32_t, int>* seen = nullptr) {
    for (int i = 0; i < 400; ++i) {
        const std::string t = next(w);
        if (t.empty()) return json();
        if (w.last_op == 0x2) {
            if (seen) ++(*seen)[static_cast<std::uint32_t>(le(t, 1, 4))];
            continue;
        }
        return json::parse(t, nullptr, false);
    }
    return json();
}

}  // namespace

static void a_foxglove_client_gets_server_info_and_the_channels(void**) {
    Ws w;
    assert_true(w.open(g_fix->rig.http_port, 0, "foo, foxglove.websocket.v1"));
    assert_non_null(strstr(w.handshake.c_str(), "Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n"));
    const json info = next_json(w);
    assert_string_equal(info.value("op", "").c_str(), "serverInfo");
    assert_true(info["capabilities"].is_array());
    const json adv = next_json(w);
    assert_string_equal(adv.value("op", "").c_str(), "advertise");
    assert_int_equal(adv["channels"].size(), 3);
    std::set<std::string> topics;
    for (const json& c : adv["channels"]) {
        assert_string_equal(c["encoding"].get<std::string>().c_str(), "json");
        assert_string_equal(c["schemaEncoding"].get<std::string>().c_str(), "jsonschema");
        const json schema = json::parse(c["schema"].get<std::string>(), nullptr, false);
        assert_true(schema.is_object() && schema["type"] == "object" && schema["properties"].is_object());
        assert_true(c["id"].is_number_unsigned() && c["schemaName"].is_string());
        topics.insert(c["topic"].get<std::string>());
    }
    assert_true(topics.count("/teleop/forces") && topics.count("/teleop/joints") && topics.count("/teleop/state"));
}

static void subscribed_channels_arrive_as_message_data_until_unsubscribed(void**) {
    Ws w;
    assert_true(w.open(g_fix->rig.http_port, 0, "foxglove.websocket.v1"));
    w.want_binary = true;
    assert_string_equal(next_json(w).value("op", "").c_str(), "serverInfo");
    const json adv = next_json(w);
    std::uint32_t forces = 0, joints = 0;
    for (const json& c : adv["channels"]) {
        if (c["topic"] == "/teleop/forces") forces = c["id"];
        if (c["topic"] == "/teleop/joints") joints = c["id"];
    }
    assert_true(forces != 0 && joints != 0);
    assert_true(w.send_text(json({{"op", "subscribe"}, {"subscriptions", {{{"id", 7}, {"channelId", forces}}, {{"id", 9}, {"channelId", joints}}}}}).dump()));
    std::map<std::uint32_t, json> got;
    for (int i = 0; i < 200 && got.size() < 2; ++i) {
        const std::string b = next(w);
        if (b.empty()) fail_msg("no message data");
        if (w.last_op != 0x2) fail_msg("a text message among the data: %s", b.c_str());
        assert_true(b.size() > 13);
        assert_int_equal(static_cast<std::uint8_t>(b[0]), 0x01);
        const auto sub = static_cast<std::uint32_t>(le(b, 1, 4));
        const std::uint64_t t = le(b, 5, 8);
        assert_true(t > 1'600'000'000'000'000'000ull);  // a Unix time in ns
        got[sub] = json::parse(b.substr(13), nullptr, false);
    }
    assert_int_equal(got.size(), 2);
    const json& f = got[7];
    assert_true(f["f"] == json::array({1.25, 2.5, 3.75}));
    assert_true(f["f_m"] == json(4.5));
    const json& q = got[9];
    assert_true(q["q"] == json::array({0.5, 0.75, 1.0}));
    assert_true(q["q_spread"] == json(0.25));
    // unsubscribe 7; a bad message after it: once its status is here, only subscription 9 comes
    assert_true(w.send_text(R"({"op":"unsubscribe","subscriptionIds":[7]})"));
    assert_true(w.send_text("not json"));
    const json st = next_status(w);
    assert_string_equal(st.value("op", "").c_str(), "status");
    std::map<std::uint32_t, int> seen;
    assert_true(w.send_text(R"({"op":"unsubscribe","subscriptionIds":[7]})"));  // gone: a status says so
    const json again = next_status(w, &seen);
    assert_string_equal(again.value("op", "").c_str(), "status");
    assert_non_null(strstr(again["message"].get<std::string>().c_str(), "no subscription 7"));
    for (int i = 0; i < 5; ++i) {
        const std::string b = next(w);
        assert_int_equal(w.last_op, 0x2);
        ++seen[static_cast<std::uint32_t>(le(b, 1, 4))];
    }
    assert_int_equal(seen.count(7), 0);
    assert_true(seen[9] >= 5);
}

static void bad_messages_get_a_status_not_a_close(void**) {
    Ws w;
    assert_true(w.open(g_fix->rig.http_port, 0, "foxglove.websocket.v1"));
    w.want_binary = true;
    next_json(w), next_json(w);
    const char* bad[] = {"{not json", "[1,2]", R"({"op":"frobnicate"})", R"({"op":"subscribe"})",
                         R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":99}]})",
                         R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})",
                         R"({"op":"unsubscribe","subscriptionIds":["x"]})"};
    for (const char* m : bad) {
        assert_true(w.send_text(m));
        const json st = next_status(w);
        if (st.value("op", "") != "status" || st.value("level", -1) != 2) fail_msg("%s: no error status: %s", m, st.dump().c_str());
    }
    assert_true(w.send_text(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1}]})"));
    assert_true(w.send_text(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":2}]})"));
    assert_non_null(strstr(next_status(w)["message"].get<std::string>().c_str(), "in use"));
    assert_true(w.send_frame(0x82, "\x01\x02\x03"));  // binary from the client: no clientPublish
    assert_non_null(strstr(next_status(w)["message"].get<std::string>().c_str(), "binary"));
    const std::string b = next(w);  // still open: data still comes
    assert_int_equal(w.last_op, 0x2);
    assert_int_equal(le(b, 1, 4), 1);
    assert_false(w.closed);
}

// The page's rule for Foxglove clients too: one that subscribes to everything and stops reading
// keeps one pending tick, the rest dropped and counted, while a page client sees every tick.
static void a_foxglove_client_that_stops_reading_blocks_nobody(void**) {
    Ws stuck, reader;
    assert_true(stuck.open(g_fix->rig.http_port, 2048, "foxglove.websocket.v1"));  // a small window
    assert_true(stuck.send_text(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1},{"id":2,"channelId":2},{"id":3,"channelId":3}]})"));
    assert_true(reader.open(g_fix->rig.http_port));
    std::uint64_t first = 0, last = 0, dropped_before = 0;
    int got = 0;
    const bool dropped = teleop::test::wait_until([&] {
        g_fix->m.write();
        const json f = reader.next_json(5);
        if (f.is_discarded() || f["type"] != "frame") return false;
        const std::uint64_t d = f["station"]["frames_dropped"];
        if (got++ == 0) first = f["seq"], dropped_before = d;
        last = f["seq"];
        return d > dropped_before + 50;
    }, 120);
    assert_true(dropped);
    std::printf("page client got %d frames of %llu ticks while the stuck Foxglove client's were dropped\n", got,
                static_cast<unsigned long long>(last - first + 1));
    assert_true(static_cast<double>(got) >= 0.9 * static_cast<double>(last - first + 1));
}

// Foxglove Studio's JSON Schema reader refuses a channel with a field of a type union (["number",
// "null"]) or an array without typed items; the payloads must then leave out what the station does
// not have rather than write null. This master publishes no contact, pre-contact, K_s, k_p or
// mapping: those fields are absent, and everything present is of its declared type.
static bool of_type(const json& v, const std::string& type) {
    if (type == "number") return v.is_number();
    if (type == "string") return v.is_string();
    if (type == "boolean") return v.is_boolean();
    return false;
}
static void schemas_have_one_type_per_field_and_payloads_follow_them(void**) {
    Ws w;
    assert_true(w.open(g_fix->rig.http_port, 0, "foxglove.websocket.v1"));
    w.want_binary = true;
    next_json(w);
    const json adv = next_json(w);
    std::map<std::uint32_t, json> schema_of;  // subscription id (= channel id) -> schema
    json subs = json::array();
    for (const json& c : adv["channels"]) {
        const json schema = json::parse(c["schema"].get<std::string>(), nullptr, false);
        for (const auto& [name, f] : schema["properties"].items()) {
            if (!f["type"].is_string()) fail_msg("%s.%s: type %s, not one type", c["topic"].get<std::string>().c_str(), name.c_str(), f["type"].dump().c_str());
            if (f["type"] == "array" && !(f.contains("items") && f["items"]["type"].is_string()))
                fail_msg("%s.%s: an array without items of one type", c["topic"].get<std::string>().c_str(), name.c_str());
        }
        schema_of[c["id"]] = schema;
        subs.push_back({{"id", c["id"]}, {"channelId", c["id"]}});
    }
    assert_true(w.send_text(json({{"op", "subscribe"}, {"subscriptions", subs}}).dump()));
    std::map<std::uint32_t, json> got;
    for (int i = 0; i < 300 && got.size() < schema_of.size(); ++i) {
        const std::string b = next(w);
        if (b.empty() || w.last_op != 0x2) fail_msg("no message data");
        got[static_cast<std::uint32_t>(le(b, 1, 4))] = json::parse(b.substr(13), nullptr, false);
    }
    assert_int_equal(got.size(), schema_of.size());
    for (const auto& [id, p] : got) {
        const json& schema = schema_of[id];
        for (const json& r : schema["required"]) assert_true(p.contains(r.get<std::string>()));
        for (const auto& [name, v] : p.items()) {
            if (!schema["properties"].contains(name)) fail_msg("payload field %s is not in the schema", name.c_str());
            const json& f = schema["properties"][name];
            bool ok = f["type"] == "array" ? v.is_array() && v.size() == f["minItems"].get<std::size_t>() : of_type(v, f["type"]);
            if (ok && v.is_array())
                for (const json& e : v) ok = ok && of_type(e, f["items"]["type"]);
            if (!ok) fail_msg("payload field %s = %s is not of its schema %s", name.c_str(), v.dump().c_str(), f.dump().c_str());
        }
    }
    assert_false(got[foxglove_channel::forces].contains("contact"));  // this master has none
    assert_false(got[foxglove_channel::state].contains("ks_paper"));
    assert_string_equal(got[foxglove_channel::state]["link"].get<std::string>().c_str(), "unknown");  // no link telemetry
}

// The spec: "A client may only have one subscription for each channel at a time."
static void a_second_subscription_to_a_channel_gets_a_status(void**) {
    Ws w;
    assert_true(w.open(g_fix->rig.http_port, 0, "foxglove.websocket.v1"));
    w.want_binary = true;
    next_json(w), next_json(w);
    assert_true(w.send_text(R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":1}]})"));
    assert_true(w.send_text(R"({"op":"subscribe","subscriptions":[{"id":5,"channelId":1}]})"));
    std::map<std::uint32_t, int> seen;
    const json st = next_status(w, &seen);
    if (!st.is_object() || st.value("op", "") != "status") fail_msg("no status for the second subscription of channel 1 (subscription 5 got %d messages)", seen[5]);
    assert_int_equal(st.value("level", -1), 2);
    assert_non_null(strstr(st["message"].get<std::string>().c_str(), "channel 1 is subscribed already (subscription 0)"));
    for (int i = 0; i < 5; ++i) {
        const std::string b = next(w);
        assert_int_equal(w.last_op, 0x2);
        ++seen[static_cast<std::uint32_t>(le(b, 1, 4))];
    }
    assert_int_equal(seen.count(5), 0);
    assert_true(seen[0] >= 5);
}

static void a_client_without_the_subprotocol_gets_the_page_frames(void**) {
    Ws w;
    assert_true(w.open(g_fix->rig.http_port));
    assert_null(strstr(w.handshake.c_str(), "Sec-WebSocket-Protocol"));
    const json f = json::parse(next(w), nullptr, false);
    assert_string_equal(f.value("type", "").c_str(), "frame");
}

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test(a_foxglove_client_gets_server_info_and_the_channels),
        cmocka_unit_test(subscribed_channels_arrive_as_message_data_until_unsubscribed),
        cmocka_unit_test(bad_messages_get_a_status_not_a_close),
        cmocka_unit_test(a_foxglove_client_that_stops_reading_blocks_nobody),
        cmocka_unit_test(schemas_have_one_type_per_field_and_payloads_follow_them),
        cmocka_unit_test(a_second_subscription_to_a_channel_gets_a_status),
        cmocka_unit_test(a_client_without_the_subprotocol_gets_the_page_frames),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
