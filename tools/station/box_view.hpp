// One teleopd box seen through its telemetry segment, by polling: the newest sample of its 1 kHz
// channel ("master" or "slave") and of "link", and every acknowledgement on "command". Fields are
// found by name in the segment's own header (no compile-time knowledge of the writer's structs), so
// a box of another build shows what it has and leaves the rest null. A segment that goes away (the
// box stopped, crashed or restarted) is dropped and looked for again, once a second.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "ipc/command_layout.hpp"
#include "ipc/telemetry_reader.hpp"

namespace teleop::station {

// A field's value as an unsigned integer (bits, an enumeration), if it is one: fields are read by
// name whatever their type, and a box of another build may publish NaN, -1 or 1e300 in any of
// them (a cast of those is undefined behaviour).
std::optional<std::uint32_t> as_u32(double v);

// Values of one sample by field name; missing fields are absent.
struct Values {
    std::vector<std::pair<std::string, double>> fields;
    const double* get(const std::string& name) const;
};

class BoxView {
public:
    explicit BoxView(std::string segment, std::string main_channel);

    // Drains what is new (never blocks); reopens a vanished segment at most once a second.
    // Returns the acknowledgements read this time, oldest first.
    std::vector<ipc::command::CommandAck> poll(double now_s);

    bool live() const { return reader_.has_value(); }
    const std::string& segment() const { return segment_; }
    const std::string& status() const { return status_; }  // why not live, or "live"
    const std::optional<Values>& main() const { return main_; }
    const std::optional<Values>& link() const { return link_; }
    const std::optional<ipc::command::CommandAck>& last_ack() const { return last_ack_; }
    std::uint64_t samples_lost() const { return lost_; }
    // The buttons pressed (bit b: a 0 -> 1 edge of bit b of the main channel's "buttons" field)
    // since the last call, over every sample drained, not only the newest: a press shorter than a
    // frame still counts, a button held counts once. The first sample after (re)opening sets the
    // state without edges (a button held at start is not a press).
    std::uint32_t take_pressed() { return std::exchange(pressed_, 0u); }

private:
    struct Channel {
        ipc::ChannelCursor cursor;
        std::vector<std::byte> buf;
    };
    void open(double now_s);
    void close(const std::string& why);
    static std::optional<Values> drain(Channel& c, const ipc::FieldSpec* watch = nullptr, std::uint32_t* watched = nullptr,
                                       std::uint32_t* edges = nullptr);

    std::string segment_, main_name_, status_ = "not opened yet";
    std::optional<ipc::SegmentReader> reader_;
    std::optional<Channel> main_ch_, link_ch_, ack_ch_;
    std::optional<Values> main_, link_;
    std::optional<ipc::command::CommandAck> last_ack_;
    double next_open_s_ = 0.0, next_check_s_ = 0.0;
    std::uint64_t lost_ = 0;
    const ipc::FieldSpec* buttons_ = nullptr;  // the main channel's "buttons", if it has one
    std::uint32_t held_ = 0, pressed_ = 0;
    bool held_known_ = false;
};

}  // namespace teleop::station
