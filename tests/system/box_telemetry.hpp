// A box's control and link channels in a segment of the test, attached to its control loop and
// read back as any telemetry reader would (by field name, from the schema): what the operator's
// tools see. Master or slave, by the schema and the loop it is given.
#pragma once

#include <unistd.h>

#include <memory>
#include <string>
#include <vector>

#include "ipc/telemetry_reader.hpp"
#include "ipc/telemetry_writer.hpp"
#include "tests/support/cmocka.hpp"  // last but for its users: cmocka defines fail()

namespace sys_test {

struct BoxTelemetry {
    teleop::ipc::ChannelWriter control, link;
    std::unique_ptr<teleop::ipc::Segment> seg;
    std::string name, channel;
    // `control_loop` is the box's MasterControl or SlaveControl; `channel` its channel's name.
    template <class Loop>
    BoxTelemetry(Loop& control_loop, const teleop::ipc::Schema& schema, const char* channel_name, const std::string& what)
        : name("sys-tm-" + what + "-" + std::to_string(getpid())), channel(channel_name) {
        auto s = teleop::ipc::Segment::create(name, schema);
        if (!s) fail_msg("telemetry segment: %s", s.error().c_str());
        seg = std::move(s.value());
        control = std::move(seg->writer(channel).value());
        link = std::move(seg->writer("link").value());
        control_loop.attach_telemetry(&control, &link);
    }
    // The loop holds pointers to the writers: never copied or moved (returned by guaranteed elision).
    BoxTelemetry(const BoxTelemetry&) = delete;
    BoxTelemetry& operator=(const BoxTelemetry&) = delete;
    // The newest sample's value of `field`.
    double latest(const char* field) const {
        auto r = teleop::ipc::SegmentReader::open(name);
        if (!r) fail_msg("reader: %s", r.error().c_str());
        auto c = r.value().cursor(channel, teleop::ipc::ChannelCursor::Start::oldest);
        if (!c) fail_msg("no %s channel", channel.c_str());
        const teleop::ipc::FieldSpec* f = nullptr;
        for (const teleop::ipc::FieldSpec& x : c.value().spec().fields)
            if (x.name == field) f = &x;
        if (f == nullptr) fail_msg("the %s channel publishes no %s", channel.c_str(), field);
        std::vector<unsigned char> buf(c.value().spec().effective_sample_bytes()), last(buf.size());
        bool any = false;
        while (c.value().next(buf.data()) == teleop::ipc::ChannelCursor::Poll::sample) last = buf, any = true;
        if (!any) fail_msg("the %s channel holds no sample: nothing published", channel.c_str());
        return teleop::ipc::field_value(*f, last.data());
    }
};

}  // namespace sys_test
