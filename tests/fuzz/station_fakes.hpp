// fuzz_station's fake rig: a box's telemetry segment and command ring (its acknowledgements as the
// input decides, plus forged ones), and a WebSocket client that requires JSON of every message.
#pragma once

#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "ipc/command_drain.hpp"
#include "ipc/command_ring.hpp"
#include "ipc/telemetry_writer.hpp"
#include "tests/fuzz/fuzz_check.hpp"
#include "tools/station/station.hpp"

namespace fuzz_station {

using namespace teleop;
using nlohmann::json;

// teleopd's field names (docs/telemetry.md) with its types; the other build's are all f64.
struct MasterSample {
    std::int64_t t_ns;
    double f1, f2, f3, f_m, k_p_deg_per_m, ks_confidence, ks_paper, target1, target2, target3, target_spread;
    double slave_q1, slave_q2, slave_q3, slave_q_spread;
    std::uint8_t contact, selected, link_up, homed, precontact, abort, buttons, variable_mapping;
};
struct SlaveSample {
    std::int64_t t_ns;
    double q1, q2, q3, q_spread, f1, f2, f3;
    std::uint8_t contact;
};
const char* const kMasterFields[] = {"f1", "f2", "f3", "f_m", "k_p_deg_per_m", "ks_confidence", "ks_paper", "target1",
                                     "target2", "target3", "target_spread", "slave_q1", "slave_q2", "slave_q3",
                                     "slave_q_spread", "contact", "selected", "link_up", "homed", "precontact", "abort",
                                     "buttons", "variable_mapping"};
const char* const kSlaveFields[] = {"q1", "q2", "q3", "q_spread", "f1", "f2", "f3", "contact"};
constexpr std::size_t kMasterN = sizeof kMasterFields / sizeof *kMasterFields, kSlaveN = sizeof kSlaveFields / sizeof *kSlaveFields;

// One fake box: its telemetry (main channel, "link", "command") and its command ring.
struct Box : ipc::CommandHandler {
    std::string name;
    bool master = true, f64 = false;
    std::unique_ptr<ipc::Segment> seg;
    ipc::ChannelWriter main, link, acks;
    std::unique_ptr<ipc::CommandRing> ring;
    std::unique_ptr<ipc::CommandDrain> drain;
    ipc::command::Reason verdict = ipc::command::Reason::accepted;
    std::uint8_t mapping = 0;

    ipc::command::Reason handle(const ipc::command::CommandRecord& r, ipc::CommandState& st) noexcept override {
        st.box = master ? ipc::command::kBoxMaster : ipc::command::kBoxSlave;
        if (verdict == ipc::command::Reason::accepted && r.kind == static_cast<std::uint32_t>(ipc::command::Kind::mapping))
            mapping = r.value != 0.0;
        st.variable_mapping = mapping;
        st.k_p_deg_per_m = 400.0, st.kp_min_deg_per_m = 100.0, st.kp_max_deg_per_m = 2000.0;
        return verdict;
    }

    bool create() {
        ipc::Schema s;
        auto& ch = s.channel(master ? "master" : "slave", 1000.0, 64);
        if (f64) {
            ch.field("t_ns", ipc::FieldType::i64, "ns");
            const std::size_t n = master ? kMasterN : kSlaveN;
            for (std::size_t i = 0; i < n; ++i) ch.field(master ? kMasterFields[i] : kSlaveFields[i], ipc::FieldType::f64, "");
        } else if (master) {
#define F(m) TELEOP_TELEMETRY_FIELD(ch, MasterSample, m, "")
            F(t_ns), F(f1), F(f2), F(f3), F(f_m), F(k_p_deg_per_m), F(ks_confidence), F(ks_paper), F(target1), F(target2);
            F(target3), F(target_spread), F(slave_q1), F(slave_q2), F(slave_q3), F(slave_q_spread), F(contact), F(selected);
            F(link_up), F(homed), F(precontact), F(abort), F(buttons), F(variable_mapping);
            ch.sample_size(sizeof(MasterSample));
#undef F
        } else {
#define F(m) TELEOP_TELEMETRY_FIELD(ch, SlaveSample, m, "")
            F(t_ns), F(q1), F(q2), F(q3), F(q_spread), F(f1), F(f2), F(f3), F(contact);
            ch.sample_size(sizeof(SlaveSample));
#undef F
        }
        s.channel("link", 100.0, 16).field("state", ipc::FieldType::f64, "").field("rtt_mean_us", ipc::FieldType::f64, "us");
        ipc::add_command_channel(s);
        auto g = ipc::Segment::create(name, s);
        if (!g) return std::fprintf(stderr, "fuzz_station: segment %s: %s\n", name.c_str(), g.error().c_str()), false;
        seg = std::move(g.value());
        auto w = seg->writer(master ? "master" : "slave");
        auto l = seg->writer("link");
        auto a = seg->writer("command");
        if (!w || !l || !a) return false;
        main = std::move(w.value()), link = std::move(l.value()), acks = std::move(a.value());
        auto r = ipc::CommandRing::create(name);
        if (!r) return std::fprintf(stderr, "fuzz_station: ring %s: %s\n", name.c_str(), r.error().c_str()), false;
        ring = std::move(r.value());
        drain = std::make_unique<ipc::CommandDrain>(*ring, *this, &acks);
        return true;
    }
    void destroy() { drain.reset(), ring.reset(), seg.reset(); }

    // A sample: each field a value the input picks (ordinary, or what no sane box sends).
    void write(FuzzedDataProvider& in, std::int64_t t) {
        const auto value = [&]() -> double {
            switch (in.ConsumeIntegralInRange<int>(0, 5)) {
                case 0: return NAN;
                case 1: return in.ConsumeBool() ? INFINITY : -INFINITY;
                case 2: return in.ConsumeFloatingPoint<double>();
                default: return in.ConsumeIntegralInRange<int>(-2, 9);
            }
        };
        alignas(8) std::byte sample[256]{};
        std::memcpy(sample, &t, sizeof t);
        const std::size_t n = master ? kMasterN : kSlaveN;
        if (f64) {
            for (std::size_t i = 0; i < n; ++i) {
                const double v = value();
                std::memcpy(sample + 8 + 8 * i, &v, sizeof v);
            }
        } else if (master) {
            MasterSample m{};
            m.t_ns = t;
            double* d = &m.f1;
            for (int i = 0; i < 15; ++i) d[i] = value();
            std::uint8_t* b = &m.contact;
            for (int i = 0; i < 8; ++i) b[i] = in.ConsumeIntegral<std::uint8_t>();
            std::memcpy(sample, &m, sizeof m);
        } else {
            SlaveSample s{};
            s.t_ns = t;
            double* d = &s.q1;
            for (int i = 0; i < 7; ++i) d[i] = value();
            s.contact = in.ConsumeIntegral<std::uint8_t>();
            std::memcpy(sample, &s, sizeof s);
        }
        main.write(sample);
        const double l[2] = {value(), value()};
        link.write(l);
    }
    // An acknowledgement no drain wrote: any bytes (a box of another build, or a broken one).
    void forge_ack(FuzzedDataProvider& in) {
        ipc::command::CommandAck a{};
        const std::vector<std::uint8_t> b = in.ConsumeBytes<std::uint8_t>(sizeof a);
        if (!b.empty()) std::memcpy(&a, b.data(), b.size());
        if (in.ConsumeBool()) a.seq = in.ConsumeIntegralInRange<std::uint64_t>(0, 8);  // one the station may wait for
        acks.write(&a);
    }
};

// A WebSocket client as the station sees it: every message and frame must be JSON.
struct FakeClient final : station::Client {
    void push_frame(std::shared_ptr<const std::string> frame, std::shared_ptr<const station::foxglove::Sample> sample) override {
        const json j = json::parse(*frame + "}", nullptr, false);
        FUZZ_REQUIRE(j.is_object() && j.value("type", "") == "frame");
        for (const std::string& p : sample->payload) {
            const json pj = json::parse(p, nullptr, false);
            FUZZ_REQUIRE(pj.is_object());
            // one type per schema field: a value the station does not have is left out, never null
            for (const auto& [key, v] : pj.items()) {
                FUZZ_REQUIRE(!v.is_null());
                if (v.is_array())
                    for (const json& e : v) FUZZ_REQUIRE(!e.is_null() && e.type() == v[0].type());
            }
        }
        ++frames;
    }
    void send_text(std::string text) override {
        const json j = json::parse(text, nullptr, false);
        FUZZ_REQUIRE(j.is_object() && j.contains("type") && j["type"].is_string());
        ++texts;
    }
    std::uint64_t frames = 0, texts = 0;
};

}  // namespace fuzz_station
