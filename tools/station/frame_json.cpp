#include "tools/station/frame_json.hpp"

#include <optional>

#include "control/precontact.hpp"
#include "tools/station/request.hpp"

namespace teleop::station {

using nlohmann::json;

namespace {

json num(const Values& v, const char* name) {
    const double* x = v.get(name);
    return x ? json(*x) : json();
}
// Bits and enumerations only from values that are such (as_u32: a box of another build may send
// anything in a field); otherwise null, as for a field it does not have.
json bits(const Values& v, const char* name) {
    const double* x = v.get(name);
    const std::optional<std::uint32_t> b = x ? as_u32(*x) : std::nullopt;
    if (!b) return json();
    return json::array({(*b & 1u) != 0, (*b & 2u) != 0, (*b & 4u) != 0});
}
template <class E>
json enum_name(const Values& v, const char* name, E last) {
    const double* x = v.get(name);
    const std::optional<std::uint32_t> e = x ? as_u32(*x) : std::nullopt;
    if (!e || *e > static_cast<std::uint32_t>(last)) return json();
    return control::to_string(static_cast<E>(*e));
}

const char* link_state_name(double s) { return s == 1.0 ? "up" : s == 2.0 ? "lost" : s == 0.0 ? "down" : "?"; }

}  // namespace

json master_json(const BoxView& b) {
    json j = {{"segment", b.segment()}, {"live", b.live()}, {"status", b.status()}};
    if (!b.live() || !b.main()) return j;
    const Values& m = *b.main();
    j["t_ns"] = num(m, "t_ns");
    j["f"] = {num(m, "f1"), num(m, "f2"), num(m, "f3")};
    j["f_m"] = num(m, "f_m");
    j["contact"] = bits(m, "contact");
    j["selected"] = bits(m, "selected");
    j["link_up"] = num(m, "link_up") == json(1.0);
    j["homed"] = num(m, "homed") == json(1.0);
    j["precontact"] = enum_name(m, "precontact", control::PreContactState::aborted);
    j["abort"] = enum_name(m, "abort", control::PreContactAbort::cancelled);
    j["k_p_deg_per_m"] = num(m, "k_p_deg_per_m");
    const json conf = num(m, "ks_confidence");
    j["ks_confidence"] = conf;
    j["ks_paper"] = conf.is_number() && conf.get<double>() > 0 ? num(m, "ks_paper") : json();  // once known
    j["targets"] = {num(m, "target1"), num(m, "target2"), num(m, "target3"), num(m, "target_spread")};
    // the slave's measured angles from the link report: the hand drawn when the slave's telemetry is elsewhere
    j["slave_q"] = {num(m, "slave_q1"), num(m, "slave_q2"), num(m, "slave_q3"), num(m, "slave_q_spread")};
    j["buttons"] = num(m, "buttons");
    const json vm = num(m, "variable_mapping");
    j["mapping"] = vm.is_number() ? json(vm.get<double>() != 0 ? "variable" : "constant") : json();
    return j;
}

json slave_json(const BoxView& b) {
    json j = {{"segment", b.segment()}, {"live", b.live()}, {"status", b.status()}};
    if (!b.live() || !b.main()) return j;
    const Values& s = *b.main();
    j["t_ns"] = num(s, "t_ns");
    j["q"] = {num(s, "q1"), num(s, "q2"), num(s, "q3")};
    j["q_spread"] = num(s, "q_spread");
    j["contact"] = bits(s, "contact");
    j["f"] = {num(s, "f1"), num(s, "f2"), num(s, "f3")};
    return j;
}

json link_json(const BoxView& master, const BoxView& slave) {
    json link = {{"state", "unknown"}};
    const BoxView& lb = master.live() ? master : slave;
    if (lb.live() && lb.link())
        if (const double* s = lb.link()->get("state")) link = {{"state", link_state_name(*s)}, {"rtt_mean_us", num(*lb.link(), "rtt_mean_us")}};
    if (!master.live() && !slave.live()) link["state"] = "no box";
    return link;
}

}  // namespace teleop::station
