// --watch and --csv: poll a segment's cursors (every millisecond: the tool is not real-time and
// must not spin a core the loops need) and print what they deliver.
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "control/precontact.hpp"
#include "ipc/command_layout.hpp"
#include "ipc/command_ring.hpp"
#include "ipc/link/safety.hpp"
#include "ipc/link/wire.hpp"
#include "ipc/telemetry_reader.hpp"
#include "rt/app/loop_names.hpp"
#include "tools/teleop-telemetry/commands.hpp"

namespace teleop::tools {

using namespace teleop::ipc;

namespace {

double now_s() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9;
}

void nap_ms(double ms) {
    const auto ns = static_cast<long>(ms * 1e6);
    timespec t{ns / 1'000'000'000, ns % 1'000'000'000};
    nanosleep(&t, nullptr);
}

std::optional<SegmentReader> open_or_report(const std::string& name) {
    auto r = SegmentReader::open(name);
    if (!r) {
        std::fprintf(stderr, "teleop-telemetry: %s\n", r.error().c_str());
        return std::nullopt;
    }
    return std::move(r).value();
}

// The box a teleopd segment belongs to: the name of its control channel ("master" or "slave"),
// or "" for another segment.
std::string box_of(const SegmentInfo& info) {
    for (const ChannelSpec& c : info.channels)
        if (c.name == "master" || c.name == "slave") return c.name;
    return "";
}

// The loop a field of the "loops" channel is about: its `_i` suffix named by the box's loop
// table (rt/app/loop_names.hpp), e.g. ticks_0 of the master is falcon-io's.
const char* loop_of(const std::string& box, const std::string& field) {
    const std::size_t us = field.rfind('_');
    if (us == std::string::npos || us + 2 != field.size() || field[us + 1] < '0' || field[us + 1] > '9') return nullptr;
    return app::loop_name(box, static_cast<std::size_t>(field[us + 1] - '0'));
}

// The enum fields of teleopd's channels by name (docs/teleopd.md), so the viewer shows
// "6 (aborted)", not a bare 6, and the loops channel's columns by the loop's name. Other segments
// have none of these channel/field pairs.
const char* enum_name(const std::string& box, const std::string& channel, const std::string& field,
                      const std::byte* sample, const FieldSpec& f) {
    if (channel == "loops") return loop_of(box, field);
    if (f.type != FieldType::u8) return nullptr;
    const auto v = static_cast<std::uint8_t>(sample[f.offset]);
    if (channel == "command" && field == "precontact") return control::to_string(static_cast<control::PreContactState>(v));
    if (channel == "command" && field == "kind") return kind_name(static_cast<command::Kind>(v));
    if (channel == "command" && field == "reason") return reason_text(static_cast<command::Reason>(v));
    if (channel == "master" && field == "precontact") return control::to_string(static_cast<control::PreContactState>(v));
    if (channel == "master" && field == "abort") return control::to_string(static_cast<control::PreContactAbort>(v));
    if ((channel == "master" || channel == "slave") && field == "mode") return link::to_string(static_cast<link::Mode>(v));
    if ((channel == "slave" && field == "state") || (channel == "master" && field == "slave_state"))
        return link::to_string(static_cast<link::SlaveState>(v));
    if (channel == "link" && field == "state") return link::to_string(static_cast<link::LinkState>(v));
    return nullptr;
}

struct Tracked {
    ChannelCursor cursor;
    std::vector<std::byte> last;  // newest sample seen
    bool have = false;
    std::uint64_t written_at_frame = 0;
};

void report_lost(const std::vector<Tracked>& ch) {
    for (const Tracked& t : ch) {
        std::fprintf(stderr, "teleop-telemetry: channel '%s': %llu samples read, %llu lost\n", t.cursor.spec().name.c_str(),
                     static_cast<unsigned long long>(t.cursor.delivered()),
                     static_cast<unsigned long long>(t.cursor.lost()));
    }
}

// True when the writer is gone for good (closed, crashed or replaced): nothing new will come.
bool writer_gone(const SegmentReader& r, const char** why) {
    const WriterState s = r.writer_state();
    *why = writer_state_name(s);
    return s != WriterState::live;
}

}  // namespace

int cmd_watch(const Options& o) {
    auto reader = open_or_report(o.segment);
    if (!reader) return 1;
    const SegmentInfo& info = reader->info();
    std::vector<Tracked> ch;
    for (std::size_t i = 0; i < info.channels.size(); ++i) {
        ch.push_back(Tracked{reader->cursor(i), std::vector<std::byte>(info.channels[i].sample_bytes), false, 0});
        ch.back().written_at_frame = ch.back().cursor.written();
    }
    const bool tty = isatty(STDOUT_FILENO) != 0;
    const std::string box = box_of(info);
    const double start = now_s();
    double frame_at = start;
    std::vector<std::byte> buf(kMaxSampleBytes);
    while (!stop_requested() && (o.duration_s <= 0 || now_s() - start < o.duration_s)) {
        for (Tracked& t : ch) {
            while (t.cursor.next(buf.data()) == ChannelCursor::Poll::sample) {
                std::copy(buf.begin(), buf.begin() + static_cast<long>(t.last.size()), t.last.begin());
                t.have = true;
            }
        }
        const double now = now_s();
        if (now - frame_at < o.interval_ms * 1e-3) {
            nap_ms(1);
            continue;
        }
        const double dt = now - frame_at;
        frame_at = now;
        const char* state = "";
        writer_gone(*reader, &state);
        if (tty) std::printf("\x1b[H\x1b[2J");
        std::printf("segment %s  writer pid %d (%s)  %llu bytes  layout v%u\n", info.path.c_str(), info.writer_pid, state,
                    static_cast<unsigned long long>(info.total_bytes), info.version);
        for (Tracked& t : ch) {
            const ChannelSpec& c = t.cursor.spec();
            const std::uint64_t w = t.cursor.written();
            std::printf("\n[%s]  nominal %.1f Hz  measured %.1f Hz  written %llu  lost by this viewer %llu  ring %u\n",
                        c.name.c_str(), c.rate_hz, static_cast<double>(w - t.written_at_frame) / dt,
                        static_cast<unsigned long long>(w), static_cast<unsigned long long>(t.cursor.lost()), c.capacity);
            t.written_at_frame = w;
            for (const FieldSpec& f : c.fields) {
                char text[48] = "-";
                if (t.have) format_field(f, t.last.data(), text, sizeof text);
                const char* name = t.have || c.name == "loops" ? enum_name(box, c.name, f.name, t.last.data(), f) : nullptr;
                std::printf("  %-24s %24s %s%s%s%s\n", f.name.c_str(), text, f.unit.c_str(),
                            name ? (f.unit.empty() ? "(" : " (") : "", name ? name : "", name ? ")" : "");
            }
        }
        std::fflush(stdout);
    }
    report_lost(ch);
    return 0;
}

// What lines up a recording with the other box's (wide rows only): the wall clock of each sample
// (its t_ns plus CLOCK_REALTIME - CLOCK_MONOTONIC when the recording started; the boxes' clocks
// are as good as their NTP/PTP) and the link's session id, the same on both boxes.
struct LineUp {
    const FieldSpec* t_ns = nullptr;      // the channel's monotonic time, if it has one
    std::optional<ChannelCursor> link;    // the segment's link channel, if it has session_id
    const FieldSpec* session = nullptr;
    const FieldSpec* link_t = nullptr;
    std::vector<std::byte> pending = std::vector<std::byte>(kMaxSampleBytes);  // a link sample not yet due
    bool have_pending = false;
    std::int64_t wall_offset_ns = 0;
    std::string session_text = "0";

    LineUp(const SegmentReader& r, const ChannelSpec& c) {
        for (const FieldSpec& f : c.fields)
            if (f.name == "t_ns" && f.type == FieldType::i64) t_ns = &f;
        timespec rt{}, mono{};
        clock_gettime(CLOCK_REALTIME, &rt);
        clock_gettime(CLOCK_MONOTONIC, &mono);
        wall_offset_ns = (rt.tv_sec - mono.tv_sec) * 1'000'000'000LL + (rt.tv_nsec - mono.tv_nsec);
        auto l = r.cursor("link", ChannelCursor::Start::oldest);
        if (!l) return;
        for (const FieldSpec& f : l.value().spec().fields) {
            if (f.name == "session_id") session = &f;
            if (f.name == "t_ns") link_t = &f;
        }
        if (session && link_t) link.emplace(std::move(l).value());
        else session = nullptr;
    }
    std::string header() const {
        return std::string(t_ns ? ",wall_ns [ns]" : "") + (session ? ",session_id" : "");
    }
    static std::int64_t time_of(const FieldSpec& f, const std::byte* sample) {
        std::int64_t t = 0;
        std::memcpy(&t, sample + f.offset, sizeof t);
        return t;
    }
    // The columns for `sample`: the session id of the newest link sample not later than it.
    std::string columns(const std::byte* sample) {
        const std::int64_t t = t_ns ? time_of(*t_ns, sample) : INT64_MAX;
        while (link) {
            if (!have_pending && link->next(pending.data()) != ChannelCursor::Poll::sample) break;
            have_pending = true;
            if (time_of(*link_t, pending.data()) > t) break;
            char text[32];
            format_field(*session, pending.data(), text, sizeof text);
            session_text = text;
            have_pending = false;
        }
        std::string out;
        if (t_ns) out += "," + std::to_string(t + wall_offset_ns);
        if (session) out += "," + session_text;
        return out;
    }
};

int cmd_csv(const Options& o) {
    auto reader = open_or_report(o.segment);
    if (!reader) return 1;
    const SegmentInfo& info = reader->info();
    const auto from = o.from_oldest ? ChannelCursor::Start::oldest : ChannelCursor::Start::latest;
    std::vector<Tracked> ch;
    if (!o.channel.empty()) {
        auto c = reader->cursor(o.channel, from);
        if (!c) {
            std::fprintf(stderr, "teleop-telemetry: %s\n", c.error().c_str());
            return 1;
        }
        ch.push_back(Tracked{c.value(), {}, false, 0});
    } else {
        for (std::size_t i = 0; i < info.channels.size(); ++i) ch.push_back(Tracked{reader->cursor(i, from), {}, false, 0});
    }
    const bool wide = ch.size() == 1;
    std::optional<LineUp> line_up;
    if (wide) {
        line_up.emplace(*reader, ch[0].cursor.spec());
        std::printf("sample");
        for (const FieldSpec& f : ch[0].cursor.spec().fields) {
            std::printf(",%s%s%s%s", f.name.c_str(), f.unit.empty() ? "" : " [", f.unit.c_str(), f.unit.empty() ? "" : "]");
        }
        std::printf("%s\n", line_up->header().c_str());
    } else {
        std::printf("channel,sample,field,unit,value\n");
    }
    std::vector<std::byte> buf(kMaxSampleBytes);
    const double start = now_s();
    double last_state_check = start;
    const char* why = "";
    bool gone = false;
    for (;;) {
        bool any = false, all_done = o.samples > 0;
        for (Tracked& t : ch) {
            const ChannelSpec& c = t.cursor.spec();
            while ((o.samples == 0 || t.cursor.delivered() < o.samples) &&
                   t.cursor.next(buf.data()) == ChannelCursor::Poll::sample) {
                any = true;
                const std::uint64_t n = t.cursor.position() - 1;
                char text[48];
                if (wide) {
                    std::printf("%llu", static_cast<unsigned long long>(n));
                    for (const FieldSpec& f : c.fields) {
                        format_field(f, buf.data(), text, sizeof text);
                        std::printf(",%s", text);
                    }
                    std::printf("%s\n", line_up->columns(buf.data()).c_str());
                } else {
                    for (const FieldSpec& f : c.fields) {
                        format_field(f, buf.data(), text, sizeof text);
                        std::printf("%s,%llu,%s,%s,%s\n", c.name.c_str(), static_cast<unsigned long long>(n), f.name.c_str(),
                                    f.unit.c_str(), text);
                    }
                }
            }
            if (o.samples == 0 || t.cursor.delivered() < o.samples) all_done = false;
        }
        if (std::ferror(stdout)) break;  // reader of our pipe went away
        if (all_done || stop_requested() || (o.duration_s > 0 && now_s() - start >= o.duration_s)) break;
        if (gone) break;  // drained once more after the writer left
        if (!any) {
            if (now_s() - last_state_check > 0.2) {
                last_state_check = now_s();
                gone = writer_gone(*reader, &why);
            }
            nap_ms(1);
        }
    }
    std::fflush(stdout);
    report_lost(ch);
    if (gone) {
        std::fprintf(stderr, "teleop-telemetry: writer of %s is %s: stopped\n", info.path.c_str(), why);
        return o.samples > 0 ? 1 : 0;  // asked for more samples than will ever come
    }
    return 0;
}

}  // namespace teleop::tools
