#include "rt/config/schema.hpp"

#include <limits>

namespace teleop::config::detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Spec dbl(const char* path, double* f, double lo = -kInf, double hi = kInf, const char* range = "a number") {
    return Spec{path, Type::kDouble, f, lo, hi, range};
}
Spec integer(const char* path, int* f, double lo, double hi, const char* range) {
    return Spec{path, Type::kInt, f, lo, hi, range};
}
Spec loop(const char* path, int* f, bool cpu) {
    return cpu ? integer(path, f, -1, 1023, "an integer from -1 (not pinned) to 1023")
               : integer(path, f, 0, 99, "an integer from 0 (SCHED_OTHER) to 99");
}

template <class E>
Spec choice(const char* path, E* f, std::vector<Choice> choices) {
    Spec s{path, Type::kChoice, f};
    s.choices = std::move(choices);
    s.set_choice = [f](int v) { *f = static_cast<E>(v); };
    return s;
}

}  // namespace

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
        dbl("devices.finger_lever_m", &c.finger_lever_m, 0.01, 0.2, "a length in m from 0.01 to 0.2"),

        Spec{"link.peer", Type::kIpv4, &c.link.peer},
        Spec{"link.peer_port", Type::kPort, &c.link.peer_port, 1, 65535, "a port from 1 to 65535"},
        Spec{"link.bind", Type::kIpv4, &c.link.bind},
        Spec{"link.bind_port", Type::kPort, &c.link.bind_port, 0, 65535, "a port from 0 (any) to 65535"},
        Spec{"link.key_file", Type::kPath, &c.link.key_file},
        Spec{"link.lost_after", Type::kUint32, &c.link.lost_after, 1, 1000, "an integer from 1 to 1000"},
        Spec{"link.replay_window", Type::kUint32, &c.link.replay_window, 1, 1024, "an integer from 1 to 1024"},
        Spec{"link.hello_every", Type::kUint32, &c.link.hello_every, 1, 1000, "an integer from 1 to 1000"},
        dbl("link.force_ramp_s", &c.link.force_ramp_s, 0.001, 10, "a number of seconds from 0.001 to 10"),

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

        Spec{"telemetry.name", Type::kString, &c.telemetry_name},
        Spec{"can.log_file", Type::kPath, &c.can_log_file},

        Spec{"emulation.objects", Type::kObjectList, &c.emulation.objects},
        Spec{"emulation.objects_file", Type::kPath, &c.emulation.objects_file},
        choice("emulation.operator", &c.emulation.op, {{"none", 0}, {"exp2", 1}}),
        integer("emulation.trials", &c.emulation.trials, 1, 16, "an integer from 1 to 16"),
        Spec{"emulation.seed", Type::kUint32, &c.emulation.seed, 1, 4294967295.0, "an integer from 1 to 4294967295"},

        choice("control.mapping.mode", &c.mapping, {{"variable", 0}, {"constant", 1}}),
        dbl("control.mapping.kp_constant_deg_per_m", &m.kp_constant_deg_per_m),
        dbl("control.mapping.alpha_deg_per_m", &m.alpha_deg_per_m),
        dbl("control.mapping.c_deg_per_m", &m.c_deg_per_m),
        dbl("control.mapping.kp_min_deg_per_m", &m.kp_min_deg_per_m),
        dbl("control.mapping.kp_max_deg_per_m", &m.kp_max_deg_per_m),
        dbl("control.mapping.kp_ramp_s", &m.kp_ramp_s),
        dbl("control.mapping.ks_paper_per_si", &m.ks_paper_per_si),
        dbl("control.mapping.spread_kp_deg_per_m", &m.spread_kp_deg_per_m),
        dbl("control.mapping.close_sign", &m.close_sign),
        dbl("control.mapping.finger_max_deg", &m.finger_max_deg),
        dbl("control.mapping.spread_max_deg", &m.spread_max_deg),
        dbl("control.mapping.max_grip_step_m", &m.max_grip_step_m),

        dbl("control.force.k_f", &f.k_f),
        dbl("control.force.finger_force_clamp_n", &f.finger_force_clamp_n),
        dbl("control.force.falcon_force_limit_n", &f.falcon_force_limit_n),
        dbl("control.force.grasp_cap_n", &f.grasp_cap_n),
        dbl("control.force.precontact_cap_n", &f.precontact_cap_n),

        integer("control.contact.filter_window", &k.filter_window, -kInf, kInf, "an integer"),
        dbl("control.contact.on_torque", &k.on_torque),
        dbl("control.contact.off_torque", &k.off_torque),

        dbl("control.precontact.approach_timeout_s", &p.approach_timeout_s),
        dbl("control.precontact.hold_s", &p.hold_s),
        dbl("control.precontact.abort_force_n", &p.abort_force_n),
        dbl("control.precontact.release_timeout_s", &p.release_timeout_s),
        dbl("control.precontact.contact_lost_grace_s", &p.contact_lost_grace_s),
        dbl("control.precontact.cap_ramp_s", &p.cap_ramp_s),
        dbl("control.precontact.ramp_from_n", &p.ramp_from_n),

        integer("control.estimator.update_period_ticks", &e.update_period_ticks, -kInf, kInf, "an integer"),
        Spec{"control.estimator.average_within_step", Type::kBool, &e.average_within_step},
        dbl("control.estimator.forgetting", &e.forgetting),
        dbl("control.estimator.k0", &e.k0),
        dbl("control.estimator.lambda0", &e.lambda0),
        dbl("control.estimator.p0", &e.p0),
        dbl("control.estimator.p_trace_max", &e.p_trace_max),
        choice("control.estimator.exponent_mode", &e.exponent_mode,
               {{"fixed", static_cast<int>(control::ExponentMode::fixed)},
                {"estimated", static_cast<int>(control::ExponentMode::estimated)}}),
        dbl("control.estimator.assumed_n", &e.assumed_n),
        choice("control.estimator.measure", &e.measure,
               {{"hc_k", static_cast<int>(control::StiffnessMeasure::hc_k)},
                {"secant_at_torque", static_cast<int>(control::StiffnessMeasure::secant_at_torque)}}),
        dbl("control.estimator.secant_torque", &e.secant_torque),
        dbl("control.estimator.n_min", &e.n_min),
        dbl("control.estimator.n_max", &e.n_max),
        dbl("control.estimator.n_step", &e.n_step),
        integer("control.estimator.velocity_window", &e.velocity_window, -kInf, kInf, "an integer"),
        dbl("control.estimator.x_min", &e.x_min),
        dbl("control.estimator.unload_velocity", &e.unload_velocity),
        integer("control.estimator.min_updates", &e.min_updates, -kInf, kInf, "an integer"),
        dbl("control.estimator.converged_rel_std", &e.converged_rel_std),
    };
    for (Spec& x : s) {
        const std::string path = x.path;
        if (path == "role" || path == "link.peer" || path == "link.key_file") x.required = true;
        if (path == "devices.hand") { x.required = true; x.required_role = static_cast<int>(Role::kSlave); }
        if (path == "devices.falcon") { x.required = true; x.required_role = static_cast<int>(Role::kMaster); }
    }
    return s;
}

}  // namespace teleop::config::detail
