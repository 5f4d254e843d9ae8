// What the station suites judge a client by: the master's force samples recorded while the client
// (a browser, a Foxglove client) runs, keyed by the sample's t_ns, and a file the client wrote.
#pragma once

#include <array>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "ipc/telemetry_reader.hpp"
#include "tests/station/station_rig.hpp"
#include "tests/support/cmocka.hpp"  // last but for its users: it defines fail()

namespace station_test {

using Forces = std::array<double, 4>;                     // f1 f2 f3 f_m
using ForceRecord = std::unordered_map<std::int64_t, Forces>;  // t_ns -> forces

// Drains the master's channel into `out` until the child exits (bounded): the record the client's
// output is judged by. The segment's file may exist before its header is complete: waited for.
inline bool record_while(const std::string& segment, Child& child, double bound_s, ForceRecord& out) {
    auto r = teleop::ipc::SegmentReader::open(segment);
    teleop::test::wait_until([&] { return static_cast<bool>(r = teleop::ipc::SegmentReader::open(segment)); }, 20);
    if (!r) fail_msg("%s", r.error().c_str());
    auto c = r.value().cursor("master", teleop::ipc::ChannelCursor::Start::oldest);
    if (!c) fail_msg("%s", c.error().c_str());
    const auto& spec = c.value().spec();
    const teleop::ipc::FieldSpec* f[4] = {spec.find("f1"), spec.find("f2"), spec.find("f3"), spec.find("f_m")};
    const teleop::ipc::FieldSpec* t = spec.find("t_ns");
    std::vector<std::byte> buf(spec.effective_sample_bytes());
    bool exited = false;
    teleop::test::wait_until([&] {
        while (c.value().next(buf.data()) == teleop::ipc::ChannelCursor::Poll::sample)
            out[static_cast<std::int64_t>(teleop::ipc::field_value(*t, buf.data()))] = {
                teleop::ipc::field_value(*f[0], buf.data()), teleop::ipc::field_value(*f[1], buf.data()),
                teleop::ipc::field_value(*f[2], buf.data()), teleop::ipc::field_value(*f[3], buf.data())};
        return exited = teleop::tools::wait_for(child, 0.005);
    }, bound_s);
    if (c.value().lost() > 0) fail_msg("the test's own telemetry record lost %llu samples", static_cast<unsigned long long>(c.value().lost()));
    return exited;
}

inline std::string read_text(const std::string& path) {
    std::ifstream in(path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

}  // namespace station_test
