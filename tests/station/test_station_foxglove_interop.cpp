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
#include "tests/station/client_record.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace station_test;
using nlohmann::json;

namespace {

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
    ForceRecord rec;
    const bool done = record_while(rig.seg_m, node, 30, rec);
    std::printf("%s", s.read("node.log").c_str());
    if (!done) fail_msg("interop.mjs did not finish within 30 s");
    const json r = json::parse(read_text(s.dir + "/interop.json"), nullptr, false);
    if (r.is_discarded() || r.contains("error") || node.status != 0)
        fail_msg("interop.mjs failed (exit %d): %s", node.status, r.is_discarded() ? "no record" : r.value("error", "?").c_str());
    // every key read through need(): a record without it fails with its name, never reads past it
    const auto need = [](const json& o, const char* k) -> const json& {
        if (!o.is_object() || !o.contains(k)) fail_msg("interop record: no \"%s\" in %s", k, o.dump().substr(0, 200).c_str());
        return o.find(k).value();
    };
    const auto number = [](const json& v, const char* what) {
        if (!v.is_number()) fail_msg("interop record: %s is not a number", what);
        return v.get<double>();
    };
    assert_true(need(r, "errors").empty());

    // the forces as decoded by the library: the master's samples, value for value
    const json& messages = need(r, "messages");
    const json& forces = need(messages, "/teleop/forces");
    assert_true(forces.is_array() && forces.size() >= 10);
    for (const json& m : forces) {
        const json& p = need(m, "payload");
        const auto t = static_cast<std::int64_t>(number(need(p, "t_ns"), "t_ns"));
        const auto it = rec.find(t);
        if (it == rec.end()) fail_msg("/teleop/forces names t_ns %lld, which the master never published", static_cast<long long>(t));
        const json& f = need(p, "f");
        if (!f.is_array() || f.size() != 3) fail_msg("/teleop/forces f: not 3 forces");
        for (std::size_t i = 0; i < 3; ++i)
            if (number(f[i], "f[i]") != it->second[i]) fail_msg("f[%zu] %.9g N, the sample has %.9g N", i, f[i].get<double>(), it->second[i]);
        if (number(need(p, "f_m"), "f_m") != it->second[3]) fail_msg("f_m %.9g N, the sample has %.9g N", need(p, "f_m").get<double>(), it->second[3]);
    }
    // the slave's own angles (its telemetry is on this machine) and the link the master sees
    for (const json& m : need(messages, "/teleop/joints")) {
        const json& source = need(need(m, "payload"), "source");
        assert_true(source.is_string() && source.get<std::string>() == "slave");
    }
    int up = 0;
    for (const json& m : need(messages, "/teleop/state")) up += need(need(m, "payload"), "link") == "up";
    assert_true(up > 0);
    std::printf("%zu forces messages matched the master's telemetry (%zu samples recorded)\n", forces.size(), rec.size());
}

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test_teardown(foxglove_client_library_reads_the_station, stop_all),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
