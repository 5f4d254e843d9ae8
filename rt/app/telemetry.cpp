#include "rt/app/telemetry.hpp"

namespace teleop::app {
namespace {

// The channels: name, nominal rate, ring slots. One row each, read by the schemas and the docs.
constexpr ipc::ChannelRow kSlave{"slave", 1000.0, 8192}, kMaster{"master", 1000.0, 8192},
    kLink{"link", 10.0, 256}, kLoops{"loops", 10.0, 256},
    // per chores tick, kLatencyBins / kLatencySlice records per loop (45 on the slave): 4.5 s of them
    kLatency{"latency", 10.0, 2048};

// The channels every box publishes after its control channel.
void add_link_and_loops(ipc::Schema& s) {
    TELEOP_TM_ADD_FIELDS(s, kLink, LinkSample, TELEOP_LINK_SAMPLE);
    TELEOP_TM_ADD_FIELDS(s, kLoops, LoopsSample, TELEOP_LOOPS_SAMPLE);
    TELEOP_TM_ADD_FIELDS(s, kLatency, LatencySample, TELEOP_LATENCY_SAMPLE);
}

}  // namespace

ipc::Schema slave_schema() {
    ipc::Schema s;
    TELEOP_TM_ADD_FIELDS(s, kSlave, SlaveSample, TELEOP_SLAVE_SAMPLE);
    add_link_and_loops(s);
    return s;
}

ipc::Schema master_schema() {
    ipc::Schema s;
    TELEOP_TM_ADD_FIELDS(s, kMaster, MasterSample, TELEOP_MASTER_SAMPLE);
    add_link_and_loops(s);
    return s;
}

std::vector<ipc::FieldDoc> field_docs() {
    std::vector<ipc::FieldDoc> out;
    TELEOP_TM_ADD_DOCS(out, kSlave, TELEOP_SLAVE_SAMPLE);
    TELEOP_TM_ADD_DOCS(out, kMaster, TELEOP_MASTER_SAMPLE);
    TELEOP_TM_ADD_DOCS(out, kLink, TELEOP_LINK_SAMPLE);
    TELEOP_TM_ADD_DOCS(out, kLoops, TELEOP_LOOPS_SAMPLE);
    TELEOP_TM_ADD_DOCS(out, kLatency, TELEOP_LATENCY_SAMPLE);
    return out;
}

LinkSample link_sample(std::int64_t t_ns, const link::Endpoint& e) noexcept {
    const link::Supervision& s = e.supervision();
    const link::LinkCounters& c = e.counters();
    LinkSample l{};
    TELEOP_TM_FILL(l, TELEOP_LINK_SAMPLE);
    return l;
}

}  // namespace teleop::app
