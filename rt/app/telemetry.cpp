#include "rt/app/telemetry.hpp"

#include <cstddef>
#include <string>

namespace teleop::app {
namespace {

// The schema side of a record list: each field at its member's offset, with its member's type.
#define TELEOP_TM_FIELD(type, name, unit, meaning) TELEOP_TELEMETRY_FIELD(ch, Sample, name, unit);
#define TELEOP_TM_ARRAY_FIELD(type, name, count, prefix, unit, meaning)                                 \
    for (std::uint32_t i = 0; i < (count); ++i)                                                         \
        ch.field_at(prefix + std::to_string(i), ipc::field_type_of<type>(), unit,                      \
                    static_cast<std::uint32_t>(offsetof(Sample, name) + sizeof(type) * i));
#define TELEOP_TM_NO_FIELD(name, count)

#define TELEOP_TM_FIELDS_FN(fn, Struct, list)                                                           \
    void fn(ipc::ChannelSpec& ch) {                                                                     \
        using Sample = Struct;                                                                          \
        list(TELEOP_TM_FIELD, TELEOP_TM_ARRAY_FIELD, TELEOP_TM_NO_FIELD)                                \
    }
TELEOP_TM_FIELDS_FN(slave_fields, SlaveSample, TELEOP_SLAVE_SAMPLE)
TELEOP_TM_FIELDS_FN(master_fields, MasterSample, TELEOP_MASTER_SAMPLE)
TELEOP_TM_FIELDS_FN(link_fields, LinkSample, TELEOP_LINK_SAMPLE)
TELEOP_TM_FIELDS_FN(loops_fields, LoopsSample, TELEOP_LOOPS_SAMPLE)

// The channels: name, nominal rate, ring slots. One row each, read by the schemas and the docs.
struct ChannelRow {
    const char* name;
    double rate_hz;
    std::uint32_t capacity;
};
constexpr ChannelRow kSlave{"slave", 1000.0, 8192}, kMaster{"master", 1000.0, 8192}, kLink{"link", 10.0, 256},
    kLoops{"loops", 10.0, 256};

template <class Sample>
void add(ipc::Schema& s, const ChannelRow& r, void (*fields)(ipc::ChannelSpec&)) {
    auto& ch = s.channel(r.name, r.rate_hz, r.capacity);
    ch.sample_size(sizeof(Sample));
    fields(ch);
}

// The docs side: one row per published field.
#define TELEOP_TM_DOC(type, name, unit, meaning) out.push_back({channel, #name, unit, meaning});
#define TELEOP_TM_ARRAY_DOC(type, name, count, prefix, unit, meaning)                                   \
    for (int i = 0; i < (count); ++i) out.push_back({channel, prefix + std::to_string(i), unit, meaning});
#define TELEOP_TM_DOCS(list, row)                                                                       \
    do {                                                                                                \
        const std::string channel = (row).name;                                                         \
        list(TELEOP_TM_DOC, TELEOP_TM_ARRAY_DOC, TELEOP_TM_NO_FIELD)                                    \
    } while (false)

}  // namespace

ipc::Schema slave_schema() {
    ipc::Schema s;
    add<SlaveSample>(s, kSlave, slave_fields);
    add<LinkSample>(s, kLink, link_fields);
    add<LoopsSample>(s, kLoops, loops_fields);
    return s;
}

ipc::Schema master_schema() {
    ipc::Schema s;
    add<MasterSample>(s, kMaster, master_fields);
    add<LinkSample>(s, kLink, link_fields);
    add<LoopsSample>(s, kLoops, loops_fields);
    return s;
}

std::vector<FieldDoc> field_docs() {
    std::vector<FieldDoc> out;
    TELEOP_TM_DOCS(TELEOP_SLAVE_SAMPLE, kSlave);
    TELEOP_TM_DOCS(TELEOP_MASTER_SAMPLE, kMaster);
    TELEOP_TM_DOCS(TELEOP_LINK_SAMPLE, kLink);
    TELEOP_TM_DOCS(TELEOP_LOOPS_SAMPLE, kLoops);
    return out;
}

LinkSample link_sample(std::int64_t t_ns, const link::Endpoint& e) noexcept {
    LinkSample l{};
    l.t_ns = t_ns;
    l.state = static_cast<std::uint8_t>(e.decision().state);
    const link::Supervision& s = e.supervision();
    l.success_rate = s.success_rate();
    l.rtt_last_us = static_cast<double>(s.rtt().last()) * 1e-3;
    l.rtt_mean_us = static_cast<double>(s.rtt().mean()) * 1e-3;
    l.rtt_p99_us = static_cast<double>(s.rtt().quantile(0.99)) * 1e-3;
    l.rtt_max_us = static_cast<double>(s.rtt().max()) * 1e-3;
    const link::LinkCounters& c = e.counters();
    l.fresh = c.fresh.load(std::memory_order_relaxed);
    l.sent = c.sent.load(std::memory_order_relaxed);
    l.missing = s.packets_missing();
    l.dropped = c.total_drops();
    l.sessions = c.sessions.load(std::memory_order_relaxed);
    l.losses = c.losses.load(std::memory_order_relaxed);
    l.missed_cycles = s.missed_cycles();
    l.session_id = e.session_id();
    return l;
}


}  // namespace teleop::app
