// --list, --remove-stale and --demo.
#include <sys/mman.h>
#include <time.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "ipc/telemetry_reader.hpp"
#include "ipc/telemetry_writer.hpp"
#include "tools/teleop-telemetry/commands.hpp"

namespace teleop::tools {

using namespace teleop::ipc;

int cmd_list() {
    const auto segs = list_segments();
    if (segs.empty()) {
        std::printf("no telemetry segments in /dev/shm (writers create /dev/shm/teleop-<name>)\n");
        return 0;
    }
    std::printf("%-24s %10s %8s %8s  %s\n", "NAME", "BYTES", "CHANNELS", "PID", "STATE");
    for (const SegmentListing& l : segs) {
        if (!l.error.empty()) {
            std::printf("%-24s %10llu %8s %8s  unreadable: %s\n", l.name.c_str(),
                        static_cast<unsigned long long>(l.file_bytes), "-", "-", l.error.c_str());
            continue;
        }
        std::string chans;
        for (const ChannelSpec& c : l.info.channels) chans += (chans.empty() ? "" : " ") + c.name;
        std::printf("%-24s %10llu %8zu %8d  %s  [%s]\n", l.name.c_str(), static_cast<unsigned long long>(l.file_bytes),
                    l.info.channels.size(), l.info.writer_pid, writer_state_name(l.state), chans.c_str());
    }
    return 0;
}

int cmd_remove_stale() {
    int removed = 0, failed = 0;
    for (const SegmentListing& l : list_segments()) {
        // Only segments that decode and whose writer is gone; an unreadable file may be a writer
        // still starting up, and a foreign file is not ours to judge.
        if (!l.error.empty() || l.state != WriterState::dead) continue;
        if (shm_unlink(segment_shm_name(l.name).c_str()) == 0) {
            std::printf("removed %s (writer pid %d not running)\n", l.path.c_str(), l.info.writer_pid);
            ++removed;
        } else {
            std::fprintf(stderr, "teleop-telemetry: cannot remove %s: %s\n", l.path.c_str(), std::strerror(errno));
            ++failed;
        }
    }
    if (removed == 0 && failed == 0) std::printf("no stale telemetry segments\n");
    return failed == 0 ? 0 : 1;
}

// A 1 kHz source for trying the viewer: a sine, its time, a counter. Not real time (no SCHED_FIFO).
int cmd_demo(const Options& o) {
    struct Demo {
        double t;
        double sine;
        std::uint64_t tick;
        float amplitude;
        std::uint32_t flags;
    };
    Schema schema;
    auto& ch = schema.channel("demo", 1000.0, 1024);
    TELEOP_TELEMETRY_FIELD(ch, Demo, t, "s");
    TELEOP_TELEMETRY_FIELD(ch, Demo, sine, "rad");
    TELEOP_TELEMETRY_FIELD(ch, Demo, tick, "");
    TELEOP_TELEMETRY_FIELD(ch, Demo, amplitude, "rad");
    TELEOP_TELEMETRY_FIELD(ch, Demo, flags, "");
    ch.sample_size(sizeof(Demo));
    auto& slow = schema.channel("slow", 10.0, 16);
    slow.field("count", FieldType::i64, "").field("mean", FieldType::f64, "rad");
    auto seg = Segment::create(o.segment, schema);
    if (!seg) {
        std::fprintf(stderr, "teleop-telemetry: %s\n", seg.error().c_str());
        return 1;
    }
    auto fast = std::move(seg.value()->writer("demo")).value();
    auto tenth = std::move(seg.value()->writer("slow")).value();
    std::fprintf(stderr, "teleop-telemetry: writing %s at 1 kHz%s\n", seg.value()->path().c_str(),
                 o.duration_s > 0 ? "" : " until Ctrl-C");
    timespec next{};
    clock_gettime(CLOCK_MONOTONIC, &next);
    const std::uint64_t ticks = o.duration_s > 0 ? static_cast<std::uint64_t>(o.duration_s * 1000) : ~0ull;
    double sum = 0;
    for (std::uint64_t tick = 0; tick < ticks && !stop_requested(); ++tick) {
        const double t = static_cast<double>(tick) * 1e-3;
        const Demo d{t, 0.5 * std::sin(2 * M_PI * 0.5 * t), tick, 0.5f, static_cast<std::uint32_t>(tick % 2)};
        fast.write(&d);
        sum += d.sine;
        if (tick % 100 == 99) {
            struct {
                std::int64_t count;
                double mean;
            } s{static_cast<std::int64_t>(tick + 1), sum / 100};
            tenth.write(&s);
            sum = 0;
        }
        next.tv_nsec += 1'000'000;
        if (next.tv_nsec >= 1'000'000'000) {
            next.tv_nsec -= 1'000'000'000;
            ++next.tv_sec;
        }
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    }
    return 0;  // the Segment destructor removes the file
}

}  // namespace teleop::tools
