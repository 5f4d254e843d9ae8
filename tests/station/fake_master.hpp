// A master's telemetry written by a station test itself (known values, or fields of another
// build's types): the segment and its "master" channel's writer.
#pragma once

#include <cstdio>
#include <memory>
#include <string>

#include "ipc/telemetry_writer.hpp"

namespace station_test {

struct FakeMasterSegment {
    std::unique_ptr<teleop::ipc::Segment> seg;
    teleop::ipc::ChannelWriter w;
    // Creates segment `name` with `schema` and takes its "master" channel; false (said on stderr)
    // if it cannot.
    bool create(const std::string& name, const teleop::ipc::Schema& schema) {
        auto s = teleop::ipc::Segment::create(name, schema);
        if (!s) return std::fprintf(stderr, "segment: %s\n", s.error().c_str()), false;
        seg = std::move(s.value());
        auto c = seg->writer("master");
        if (!c) return false;
        w = std::move(c.value());
        return true;
    }
};

}  // namespace station_test
