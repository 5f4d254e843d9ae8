// The station's Foxglove protocol against Foxglove's own client library (docs/station.md "Foxglove
// Studio"): an emulated teleopd pair on loopback, teleop-station in front of it, and node running
// tests/station/foxglove-interop/interop.mjs, FoxgloveClient of @foxglove/ws-protocol (versions
// pinned by that directory's package-lock.json, installed by `make deps`). The script checks the
// protocol as the library sees it (handshake, serverInfo, advertise, the schemas, Message Data,
// unsubscribe, status answers) and writes what it decoded; this suite judges the decoded forces
// against the master's telemetry, recorded here while node runs: every /teleop/forces message
// names a sample the master published and carries that sample's forces. NODE=/path/to/node runs
// it with another Node.js than /usr/bin/node.
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include <sys/stat.h>

#include "tests/station/station_rig.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace station_test;
using nlohmann::json;

namespace {

using Forces = std::array<double, 4>;  // f1 f2 f3 f_m

// Drains the master's channel into `out` (t_ns -> forces) until the child exits (bounded).
bool record_while(const std::string& segment, Child& child, double bound_s, std::unordered_map<std::int64_t, Forces>& out) {
    auto r = teleop::ipc::SegmentReader::open(segment);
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

std::string read_text(const std::string& path) {
    std::ifstream in(path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

}  // namespace

static void foxglove_client_library_reads_the_station(void**) {
    const std::string dir = sys_test::repo_root() + "/tests/station/foxglove-interop";
    struct stat st{};
    if (stat((dir + "/node_modules/@foxglove/ws-protocol/package.json").c_str(), &st) != 0)
        fail_msg("%s/node_modules has no @foxglove/ws-protocol: run make deps (npm ci there)", dir.c_str());
    Scratch s;
    Rig rig = start_rig(s, std::to_string(getpid()) + "x", "seed = 1", "objects = [\"ocean-ball\"]", {"--rate", "60"});
    if (rig.http_port < 0) fail_msg("%s", rig.why.c_str());
    // the link up first, so that every channel has the rig's values to carry
    assert_true(master_shows(rig.seg_m, [](auto v) { return v("link_up") == 1.0; }));

    std::string err;
    const char* node_env = std::getenv("NODE");  // another Node.js to try it with (default Debian's path)
    const std::string node_bin = node_env && *node_env ? node_env : "/usr/bin/node";
    Child node = start(s, "node", {node_bin, dir + "/interop.mjs", "--url", "ws://127.0.0.1:" + std::to_string(rig.http_port) + "/ws",
                                   "--out", s.dir + "/interop.json"},
                       &err);
    if (node.pid < 0) fail_msg("%s", err.c_str());
    std::unordered_map<std::int64_t, Forces> rec;
    const bool done = record_while(rig.seg_m, node, 30, rec);
    std::printf("%s", s.read("node.log").c_str());
    if (!done) fail_msg("interop.mjs did not finish within 30 s");
    const json r = json::parse(read_text(s.dir + "/interop.json"), nullptr, false);
    if (r.is_discarded() || r.contains("error") || node.status != 0)
        fail_msg("interop.mjs failed (exit %d): %s", node.status, r.is_discarded() ? "no record" : r.value("error", "?").c_str());
    assert_true(r["errors"].empty());

    // the forces as decoded by the library: the master's samples, value for value
    const json& forces = r["messages"]["/teleop/forces"];
    assert_true(forces.size() >= 10);
    for (const json& m : forces) {
        const json& p = m["payload"];
        const auto t = static_cast<std::int64_t>(p["t_ns"].get<double>());
        const auto it = rec.find(t);
        if (it == rec.end()) fail_msg("/teleop/forces names t_ns %lld, which the master never published", static_cast<long long>(t));
        for (std::size_t i = 0; i < 3; ++i)
            if (p["f"][i].get<double>() != it->second[i]) fail_msg("f[%zu] %.9g N, the sample has %.9g N", i, p["f"][i].get<double>(), it->second[i]);
        if (p["f_m"].get<double>() != it->second[3]) fail_msg("f_m %.9g N, the sample has %.9g N", p["f_m"].get<double>(), it->second[3]);
    }
    // the slave's own angles (its telemetry is on this machine) and the link the master sees
    for (const json& m : r["messages"]["/teleop/joints"]) assert_string_equal(m["payload"]["source"].get<std::string>().c_str(), "slave");
    int up = 0;
    for (const json& m : r["messages"]["/teleop/state"]) up += m["payload"]["link"] == "up";
    assert_true(up > 0);
    std::printf("%zu forces messages matched the master's telemetry (%zu samples recorded)\n", forces.size(), rec.size());
}

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test_teardown(foxglove_client_library_reads_the_station, stop_all),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
