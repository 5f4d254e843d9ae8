#include "rt/config/schema.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace teleop::config::detail {
namespace {

constexpr bool kOpen = true, kClosed = false;
constexpr const char* kHandWhy = "the BH8-280's fingertip force is 2 kg (19.6 N)";

// The why of the Falcon's range, worded from its one home.
const char* falcon_why() {
    static const std::string why = [] {
        char m[64];
        std::snprintf(m, sizeof m, "the Falcon's maximum force is %g N", falcon::kMaxForceN);
        return std::string(m);
    }();
    return why.c_str();
}

Spec num(const char* path, double* f, double lo, bool lo_open, double hi, bool hi_open, const char* why = "") {
    Spec s{path, Type::kDouble, f, lo, hi, lo_open, hi_open};
    s.why = why;
    return s;
}
Spec closed(const char* path, double* f, double lo, double hi) { return num(path, f, lo, kClosed, hi, kClosed); }
Spec positive(const char* path, double* f, double hi) { return num(path, f, 0, kOpen, hi, kClosed); }
Spec integer(const char* path, int* f, double lo, double hi) { return Spec{path, Type::kInt, f, lo, hi}; }
Spec u32(const char* path, std::uint32_t* f, double lo, double hi) { return Spec{path, Type::kUint32, f, lo, hi}; }
// Both ports from 1: port 0 would bind any port, and the peer could not be told which.
Spec port(const char* path, std::uint16_t* f) { return Spec{path, Type::kPort, f, 1, 65535}; }
Spec loop(const char* path, int* f, bool cpu) { return cpu ? integer(path, f, -1, 1023) : integer(path, f, 0, 99); }

template <class E>
Spec choice(const char* path, E* f, std::vector<Choice> choices) {
    Spec s{path, Type::kChoice, f};
    s.choices = std::move(choices);
    s.set_choice = [f](int v) { *f = static_cast<E>(v); };
    return s;
}

}  // namespace

// The ranges: what the physics, the hardware and the code can take, wide enough for every
// experiment the paper describes (k_p 100-1200 °/m of Eq. 14, α = 1.5, C = -200), narrow enough
// that no value drives a finger or the Falcon where it must not go (docs/config.md gives the why).
std::vector<Spec> schema(TeleopConfig& c) {
    control::EstimatorConfig& e = c.control.estimator;
    control::ContactConfig& k = c.control.contact;
    control::MappingConfig& m = c.control.mapping;
    control::ForceConfig& f = c.control.force;
    control::PreContactConfig& p = c.control.precontact;
    std::vector<Spec> s = {
        choice("role", &c.role, {{"master", 0}, {"slave", 1}}),
        Spec{"devices.hand", Type::kHand, &c.hand},
        Spec{"devices.falcon", Type::kFalcon, &c.falcon},
        Spec{"devices.falcon_firmware", Type::kPath, &c.falcon_firmware},
        closed("devices.finger_lever_m", &c.finger_lever_m, 0.01, 0.2),
        u32("devices.hand_probe_timeout_ms", &c.hand_probe_timeout_ms, 5, 200),

        Spec{"link.peer", Type::kIpv4, &c.link.peer},
        port("link.peer_port", &c.link.peer_port),
        Spec{"link.bind", Type::kIpv4, &c.link.bind},
        port("link.bind_port", &c.link.bind_port),
        Spec{"link.key_file", Type::kPath, &c.link.key_file},
        u32("link.lost_after", &c.link.lost_after, 1, 1000),
        u32("link.replay_window", &c.link.replay_window, 1, 1024),  // link::ReplayWindow::kMaxSize
        u32("link.hello_every", &c.link.hello_every, 1, 1000),
        closed("link.force_ramp_s", &c.link.force_ramp_s, 0.001, 1),

        choice("rt.policy", &c.rt.policy, {{"enforce", 0}, {"best_effort", 1}}),
        Spec{"rt.lock_memory", Type::kBool, &c.rt.lock_memory},
        loop("rt.io.priority", &c.rt.io.priority, false),
        loop("rt.io.cpu", &c.rt.io.cpu, true),
        loop("rt.link.priority", &c.rt.link.priority, false),
        loop("rt.link.cpu", &c.rt.link.cpu, true),
        loop("rt.estimator.priority", &c.rt.estimator.priority, false),
        loop("rt.estimator.cpu", &c.rt.estimator.cpu, true),
        loop("rt.telemetry.priority", &c.rt.telemetry.priority, false),
        loop("rt.telemetry.cpu", &c.rt.telemetry.cpu, true),
        u32("rt.stall_trip_ms", &c.rt.stall_trip_ms, 20, 60000),
        // Never shorter than the 1 ms of §3.1 (the hand's CAN schedule fills 1 Mbit/s at 1 kHz,
        // docs/can-schedule.md); at most 10 ms, where the emulated Falcon's step still integrates.
        u32("rt.period_us", &c.rt.period_us, 1000, 10000),

        Spec{"telemetry.name", Type::kString, &c.telemetry_name},
        Spec{"can.log_file", Type::kPath, &c.can_log_file},
        u32("can.log_max_mb", &c.can_log_max_mb, 1, 1000000),
        u32("can.log_sessions", &c.can_log_sessions, 0, 1000),

        Spec{"emulation.objects", Type::kObjectList, &c.emulation.objects},
        Spec{"emulation.objects_file", Type::kPath, &c.emulation.objects_file},
        choice("emulation.operator", &c.emulation.op, {{"none", 0}, {"exp2", 1}, {"participant", 2}}),
        Spec{"emulation.conditions", Type::kConditionList, &c.emulation.conditions},
        integer("emulation.trials", &c.emulation.trials, 1, kMaxEmulationTrials),
        u32("emulation.seed", &c.emulation.seed, 1, 4294967295.0),

        choice("control.mapping.mode", &c.mapping, {{"variable", 0}, {"constant", 1}}),
        closed("control.mapping.kp_constant_deg_per_m", &m.kp_constant_deg_per_m, 10, 5000),
        closed("control.mapping.alpha_deg_per_m", &m.alpha_deg_per_m, 0, 10),
        closed("control.mapping.c_deg_per_m", &m.c_deg_per_m, -5000, 5000),
        closed("control.mapping.kp_min_deg_per_m", &m.kp_min_deg_per_m, 10, 5000),
        closed("control.mapping.kp_max_deg_per_m", &m.kp_max_deg_per_m, 10, 5000),
        closed("control.mapping.kp_ramp_s", &m.kp_ramp_s, 0, 10),
        positive("control.mapping.ks_paper_per_si", &m.ks_paper_per_si, 10000),
        Spec{"control.mapping.ks_calibration", Type::kNote, &c.ks_calibration},
        closed("control.mapping.spread_kp_deg_per_m", &m.spread_kp_deg_per_m, 10, 5000),
        closed("control.mapping.close_sign", &m.close_sign, -1, 1),
        positive("control.mapping.finger_max_deg", &m.finger_max_deg, 140),
        positive("control.mapping.spread_max_deg", &m.spread_max_deg, 180),
        positive("control.mapping.max_grip_step_m", &m.max_grip_step_m, 0.02),

        closed("control.force.k_f", &f.k_f, 0.1, 2),
        num("control.force.finger_force_clamp_n", &f.finger_force_clamp_n, 0, kOpen, kHandFingerForceMaxN, kClosed, kHandWhy),
        num("control.force.falcon_force_limit_n", &f.falcon_force_limit_n, 0, kOpen, falcon::kMaxForceN, kClosed, falcon_why()),
        num("control.force.grasp_cap_n", &f.grasp_cap_n, 0, kOpen, kHandFingerForceMaxN, kClosed, kHandWhy),
        num("control.force.precontact_cap_n", &f.precontact_cap_n, 0, kOpen, kHandFingerForceMaxN, kClosed, kHandWhy),
        integer("control.force.feedback_window", &f.feedback_window, 1, 64),

        integer("control.contact.filter_window", &k.filter_window, 1, 64),
        positive("control.contact.on_torque", &k.on_torque, 1),  // the strain gauge's ±1 N·m
        num("control.contact.off_torque", &k.off_torque, 0, kClosed, 1, kOpen),

        positive("control.precontact.approach_timeout_s", &p.approach_timeout_s, 60),
        positive("control.precontact.hold_s", &p.hold_s, 10),
        num("control.precontact.abort_force_n", &p.abort_force_n, 0, kOpen, kHandFingerForceMaxN, kClosed, kHandWhy),
        positive("control.precontact.release_timeout_s", &p.release_timeout_s, 60),
        num("control.precontact.contact_lost_grace_s", &p.contact_lost_grace_s, 0, kClosed, 10, kOpen),
        closed("control.precontact.cap_ramp_s", &p.cap_ramp_s, 0, 10),
        closed("control.precontact.ramp_from_n", &p.ramp_from_n, 0, kHandFingerForceMaxN),

        integer("control.estimator.update_period_ticks", &e.update_period_ticks, 1, 1000),
        Spec{"control.estimator.average_within_step", Type::kBool, &e.average_within_step},
        num("control.estimator.forgetting", &e.forgetting, 0.9, kOpen, 1, kClosed),
        closed("control.estimator.k0", &e.k0, 0, 1e6),
        closed("control.estimator.lambda0", &e.lambda0, 0, 1e6),
        positive("control.estimator.p0", &e.p0, 1e12),
        positive("control.estimator.p_trace_max", &e.p_trace_max, 1e15),
        choice("control.estimator.exponent_mode", &e.exponent_mode,
               {{"fixed", static_cast<int>(control::ExponentMode::fixed)},
                {"estimated", static_cast<int>(control::ExponentMode::estimated)}}),
        choice("control.estimator.onset_mode", &e.onset_mode,
               {{"given", static_cast<int>(control::OnsetMode::given)},
                {"estimated", static_cast<int>(control::OnsetMode::estimated)}}),
        closed("control.estimator.assumed_n", &e.assumed_n, 0.5, 4),
        choice("control.estimator.measure", &e.measure,
               {{"hc_k", static_cast<int>(control::StiffnessMeasure::hc_k)},
                {"secant_at_torque", static_cast<int>(control::StiffnessMeasure::secant_at_torque)}}),
        num("control.estimator.secant_torque", &e.secant_torque, 0, kOpen, 1, kOpen),
        num("control.estimator.n_min", &e.n_min, 0.5, kClosed, 4, kOpen),
        num("control.estimator.n_max", &e.n_max, 0.5, kOpen, 4, kClosed),
        closed("control.estimator.n_step", &e.n_step, 0.01, 1),
        integer("control.estimator.velocity_window", &e.velocity_window, 2, 64),
        num("control.estimator.x_min", &e.x_min, 0, kClosed, 0.5, kOpen),
        closed("control.estimator.unload_velocity", &e.unload_velocity, 0, 10),
        integer("control.estimator.min_updates", &e.min_updates, 4, 10000),
        positive("control.estimator.converged_rel_std", &e.converged_rel_std, 1),

        // the camera (teleop-camera; teleopd ignores it). Sizes: what V4L2 drivers offer, from a
        // 16-pixel thumbnail to 4K; more than 60 frames a second is more than the page shows.
        Spec{"camera.device", Type::kDevice, &c.camera.device},
        Spec{"camera.bind", Type::kIpv4, &c.camera.bind},
        port("camera.port", &c.camera.port),
        u32("camera.width", &c.camera.width, 16, 4096),
        u32("camera.height", &c.camera.height, 16, 4096),
        u32("camera.fps", &c.camera.fps, 1, 60),
        u32("camera.jpeg_quality", &c.camera.jpeg_quality, 1, 100),
    };
    for (Spec& x : s) {
        const std::string path = x.path;
        if (path == "role" || path == "link.peer" || path == "link.key_file") x.required = true;
        if (path == "devices.hand") { x.required = true; x.required_role = static_cast<int>(Role::kSlave); }
        if (path == "devices.falcon") { x.required = true; x.required_role = static_cast<int>(Role::kMaster); }
    }
    return s;
}

const std::vector<Relation>& relations() {
    static const std::vector<Relation> r = {
        {"control.mapping.kp_max_deg_per_m", Side::kAtLeast, "control.mapping.kp_min_deg_per_m"},
        {"control.mapping.kp_constant_deg_per_m", Side::kAtLeast, "control.mapping.kp_min_deg_per_m"},
        {"control.mapping.kp_constant_deg_per_m", Side::kAtMost, "control.mapping.kp_max_deg_per_m"},
        {"control.force.grasp_cap_n", Side::kAtMost, "control.force.finger_force_clamp_n"},      // §3.1, §3.3
        {"control.force.precontact_cap_n", Side::kAtMost, "control.force.grasp_cap_n"},         // §2.2
        {"control.contact.off_torque", Side::kBelow, "control.contact.on_torque"},             // hysteresis
        // the fingers stop at the pre-contact cap before the abort force is reached
        {"control.precontact.abort_force_n", Side::kAtLeast, "control.force.precontact_cap_n"},
        {"control.precontact.ramp_from_n", Side::kAtMost, "control.force.precontact_cap_n"},
        {"control.precontact.contact_lost_grace_s", Side::kBelow, "control.precontact.hold_s"},
        {"control.precontact.cap_ramp_s", Side::kAtMost, "control.precontact.hold_s"},
        {"control.estimator.p_trace_max", Side::kAtLeast, "control.estimator.p0", 2},  // trace of R(0)
        {"control.estimator.n_max", Side::kAbove, "control.estimator.n_min"},
    };
    return r;
}

bool is_numeric(Type t) { return t == Type::kDouble || t == Type::kInt || t == Type::kUint32 || t == Type::kPort; }

std::string number_text(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", v);
    // Whole numbers in full below a million, or where %g would round them (4294967295).
    if (v == std::floor(v) && std::fabs(v) < 1e16 && (std::fabs(v) < 1e6 || std::strtod(buf, nullptr) != v)) {
        std::snprintf(buf, sizeof buf, "%.0f", v);
        return buf;
    }
    std::string t = buf;  // 1e+06 -> 1e6, 1e-05 -> 1e-5
    const auto e = t.find('e');
    if (e == std::string::npos) return t;
    std::string mant = t.substr(0, e), ex = t.substr(e + 1);
    const bool neg = ex[0] == '-';
    ex = ex.substr(ex[0] == '-' || ex[0] == '+' ? 1 : 0);
    while (ex.size() > 1 && ex[0] == '0') ex.erase(0, 1);
    return mant + "e" + (neg ? "-" : "") + ex;
}

std::string interval(double lo, bool lo_open, double hi, bool hi_open) {
    return std::string(lo_open ? "(" : "[") + number_text(lo) + ", " + number_text(hi) + (hi_open ? ")" : "]");
}

std::string relation_text(const Relation& r) {
    static const char* const kSide[] = {"≥ ", "> ", "≤ ", "< "};
    // The other key's name without the part it shares with the key ("kp_min_deg_per_m",
    // "force.precontact_cap_n" next to "control.precontact.abort_force_n").
    const char* shared_end = r.other;
    for (const char *a = r.key, *b = r.other; *a != '\0' && *a == *b; ++a, ++b)
        if (*b == '.') shared_end = b + 1;
    std::string t = kSide[static_cast<int>(r.side)];
    if (r.scale != 1) t += number_text(r.scale) + "·";
    return t + shared_end;
}

std::string range_text(const Spec& s) {
    if (!is_numeric(s.type)) return "";
    std::string t = interval(s.lo, s.lo_open, s.hi, s.hi_open);
    for (const Relation& r : relations())
        if (std::strcmp(r.key, s.path) == 0) t += ", " + relation_text(r);
    return t;
}

}  // namespace teleop::config::detail

namespace teleop::config {

std::vector<KeyDoc> key_docs() {
    TeleopConfig c;
    std::vector<KeyDoc> out;
    for (const detail::Spec& s : detail::schema(c)) {
        KeyDoc d{s.path, detail::range_text(s), ""};
        switch (s.type) {
        case detail::Type::kDouble: d.default_value = detail::number_text(*static_cast<const double*>(s.field)); break;
        case detail::Type::kInt: d.default_value = std::to_string(*static_cast<const int*>(s.field)); break;
        case detail::Type::kUint32: d.default_value = std::to_string(*static_cast<const std::uint32_t*>(s.field)); break;
        case detail::Type::kPort: d.default_value = std::to_string(*static_cast<const std::uint16_t*>(s.field)); break;
        default: break;
        }
        out.push_back(d);
    }
    return out;
}

}  // namespace teleop::config
