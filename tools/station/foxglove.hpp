// The station's live telemetry in Foxglove's WebSocket protocol (subprotocol
// "foxglove.websocket.v1"), so Foxglove Studio can open the rig beside the pages: on connection the
// server sends serverInfo and one advertise of its channels (JSON encoding, JSON schema); a client
// subscribes to channels and gets, per sampling tick, one binary message per subscription (opcode
// 0x01, subscription id u32 LE, receive time u64 LE ns, the JSON payload; one subscription per
// channel, as the spec has it). The schemas are of the form Studio's JSON Schema reader takes (one
// type per field): a value the station does not have is left out, never null. The same sampled-latest
// rule as the page's frames: one pending sample per client, replaced by a newer one, never queued.
// Bad client messages are answered with a status message (level 2), never by closing.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace teleop::station::foxglove {

inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";
inline constexpr std::uint8_t kMessageData = 0x01;

// The channels, their ids 1..kChannels in this order.
enum Channel : std::uint32_t { forces = 1, joints = 2, state = 3 };
inline constexpr std::size_t kChannels = 3;

// One sampling tick's payloads (JSON text per channel, from the station's frame), built once for
// every Foxglove client.
struct Sample {
    std::uint64_t t_ns = 0;  // the station's receive time (Unix ns)
    std::array<std::string, kChannels> payload;
};
std::shared_ptr<const Sample> make_sample(const nlohmann::json& frame, std::uint64_t t_unix_ns);

std::string server_info();
std::string advertise();
// Message Data for subscription `id` of one channel's payload.
std::string message_data(std::uint32_t subscription, std::uint64_t t_ns, const std::string& payload);
// A status message (level 0 info, 1 warning, 2 error).
std::string status(int level, const std::string& message);

// One client's subscriptions.
class Subscriptions {
public:
    // A text message from the client: subscribe / unsubscribe; any other (or a bad one) gives
    // the status messages to send back (empty: nothing to say).
    std::vector<std::string> on_text(const std::string& text);
    // subscription id -> channel id, in id order (the order a sample's messages are sent).
    const std::map<std::uint32_t, std::uint32_t>& active() const { return subs_; }
    std::uint64_t bad_messages = 0;

private:
    std::optional<std::uint32_t> subscription_of(std::uint32_t channel) const;
    std::map<std::uint32_t, std::uint32_t> subs_;
};

}  // namespace teleop::station::foxglove
