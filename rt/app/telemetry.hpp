// What teleopd publishes in its shared-memory segment (docs/teleopd.md lists every field):
// per box one 1 kHz channel written by the control loop (positions, forces, contact, K_s, k_p,
// state), a 10 Hz "link" channel written by the same loop (RTT, success rate, loss, drops), and a
// 10 Hz "loops" channel written by teleopd's main thread (wake-up latency, overruns per loop) and
// beside it the "latency" channel (every loop's binned wake-up latencies, rt/latency_bins.hpp).
// One writer thread per channel, as the segment requires.
#pragma once

#include <cstddef>
#include <cstdint>
#include <iterator>
#include <string>
#include <vector>

#include "ipc/link/endpoint.hpp"
#include "ipc/telemetry_record.hpp"
#include "ipc/telemetry_schema.hpp"
#include "ipc/telemetry_writer.hpp"
#include "rt/app/telemetry_records.hpp"
#include "rt/loop_counters.hpp"

namespace teleop::app {

// The records, from their one declaration (rt/app/telemetry_records.hpp).
struct SlaveSample { TELEOP_TM_STRUCT(TELEOP_SLAVE_SAMPLE) };
struct MasterSample { TELEOP_TM_STRUCT(TELEOP_MASTER_SAMPLE) };
struct LinkSample { TELEOP_TM_STRUCT(TELEOP_LINK_SAMPLE) };
struct LoopsSample { TELEOP_TM_STRUCT(TELEOP_LOOPS_SAMPLE) };
struct LatencySample { TELEOP_TM_STRUCT(TELEOP_LATENCY_SAMPLE) };
// Bins per LatencySample: a loop's rt::LatencyBins take kLatencyBins / kLatencySlice records.
inline constexpr std::size_t kLatencySlice = std::size(LatencySample{}.n);
static_assert(rt::kLatencyBins % kLatencySlice == 0);

ipc::Schema slave_schema();
ipc::Schema master_schema();

// The rows of docs/teleopd.md's field tables for these channels, from the same declaration.
std::vector<ipc::FieldDoc> field_docs();

// Fills a LinkSample from the endpoint; call from the link's own thread.
LinkSample link_sample(std::int64_t t_ns, const link::Endpoint& e) noexcept;

}  // namespace teleop::app
