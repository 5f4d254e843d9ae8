#include "rt/world/haptic_delay.hpp"

#include <cstring>
#include <memory>

namespace teleop::world {

const char* to_string(HapticStage s) noexcept {
    switch (s) {
        case HapticStage::kGripSample: return "grip_sample";
        case HapticStage::kMasterCommand: return "master_command";
        case HapticStage::kSlaveCommand: return "slave_command";
        case HapticStage::kSlaveSetpoint: return "slave_setpoint";
        case HapticStage::kFingerAngle: return "finger_angle";
        case HapticStage::kStrain: return "strain";
        case HapticStage::kHandSample: return "hand_sample";
        case HapticStage::kMasterReport: return "master_report";
        case HapticStage::kMasterForce: return "master_force";
        case HapticStage::kFalconForce: return "falcon_force";
        case HapticStage::kCount: break;
    }
    return "?";
}

namespace {

// What each stage produced by the end of a tick, per value; compared bit for bit.
struct Snapshot {
    std::array<std::array<double, 4>, kHapticStages> v{};
};

Snapshot snapshot(LockstepRig& r) {
    Snapshot s;
    auto& v = s.v;
    auto put = [&v](HapticStage st, int i, double x) { v[static_cast<std::size_t>(st)][static_cast<std::size_t>(i)] = x; };
    // z only: the axis the fingers' mapping reads (Eq. 11); x and y move with the encoders'
    // quantisation before z does
    put(HapticStage::kGripSample, 0, r.master().falcon().sample().position[2]);
    const app::MasterView& m = r.master().control().view();
    const link::MasterCommand& c = r.slave().link().command();
    const app::SlaveView& sv = r.slave().control().view();
    const app::HandSample& h = r.slave().control().hand();
    const link::SlaveReport& rep = r.master().link().report();
    const app::ForceCommand& f = r.master().falcon_io().force();
    for (int i = 0; i < 4; ++i) {
        const auto u = static_cast<std::size_t>(i);
        put(HapticStage::kMasterCommand, i, m.target[u]);
        put(HapticStage::kSlaveCommand, i, c.finger[u]);
        put(HapticStage::kSlaveSetpoint, i, sv.applied[u]);
        put(HapticStage::kFingerAngle, i, r.slave_world().hand().hand().truth(i).angle);
    }
    for (int i = 0; i < 3; ++i) {
        const auto u = static_cast<std::size_t>(i);
        put(HapticStage::kStrain, i, r.slave_world().hand().hand().truth(i).torque);
        put(HapticStage::kHandSample, i, h.torque[u]);
        put(HapticStage::kMasterReport, i, rep.force[u]);
        put(HapticStage::kFalconForce, i, f.force[u]);
    }
    put(HapticStage::kMasterForce, 0, m.f_m);
    return s;
}

bool same(const std::array<double, 4>& a, const std::array<double, 4>& b) {
    return std::memcmp(a.data(), b.data(), sizeof(double) * 4) == 0;
}

// The felt force is up and every finger is under control and touches the object: a squeeze under
// way (not the operator's clutch, which deselects the fingers).
bool squeezing(const app::MasterView& m, double f_n) {
    return m.f_m > f_n && m.mode == link::Mode::kGrasp && m.selected[0] && m.selected[1] && m.selected[2] &&
           m.contact[0] && m.contact[1] && m.contact[2];
}

}  // namespace

HapticDelayResult measure_haptic_delay(const HapticDelaySpec& spec) {
    HapticDelayResult res;
    res.first.fill(-1);
    auto a = std::make_unique<LockstepRig>();
    auto b = std::make_unique<LockstepRig>();
    if (!a->build(spec.rig, &res.error) || !b->build(spec.rig, &res.error)) return res;
    rt::LockstepRunner ra(spec.runner_seed), rb(spec.runner_seed);
    a->add_loops(ra);
    b->add_loops(rb);
    const rt::Nanos period = app::tick_period(config::RtSettings{});  // the rig's boxes run the default 1 kHz
    res.period_ms = rt::to_seconds(period) * 1e3;

    // Up to the trigger: both rigs tick for tick, identical.
    const rt::Nanos t_end = spec.limit;
    while (!squeezing(a->master().control().view(), spec.trigger_force_n)) {
        if (ra.clock().now() >= t_end || a->demo().finished()) {
            res.error = "no squeeze with F1-F3 in contact and the felt force above the trigger";
            return res;
        }
        ra.run_for(period);
        rb.run_for(period);
        const Snapshot sa = snapshot(*a), sb = snapshot(*b);
        for (int st = 0; st < kHapticStages; ++st)
            if (!same(sa.v[static_cast<std::size_t>(st)], sb.v[static_cast<std::size_t>(st)])) {
                res.error = std::string("the twin rigs differ before the step, at ") + to_string(static_cast<HapticStage>(st));
                return res;
            }
    }
    // Tick 0: the hand steps the grip in the second rig; the tick's world step applies it.
    res.step_at = rb.clock().now();
    b->master_world().displace_hand(falcon::Vec3(0, 0, spec.step_z_m));
    for (int k = 0; k < spec.max_ticks; ++k) {
        ra.run_for(period);
        rb.run_for(period);
        const Snapshot sa = snapshot(*a), sb = snapshot(*b);
        for (int st = 0; st < kHapticStages; ++st) {
            const auto u = static_cast<std::size_t>(st);
            if (res.first[u] < 0 && !same(sa.v[u], sb.v[u])) res.first[u] = k;
        }
        // the hand's tick parity where the step's set-points first left: a strain reply was
        // collected in this tick's request (GET SG went out the tick before, odd) on an even tick
        const int mc = res.first[static_cast<std::size_t>(HapticStage::kMasterCommand)];
        const int sp = res.first[static_cast<std::size_t>(HapticStage::kSlaveSetpoint)];
        if (mc == k) res.step_seq = b->master().link().sent_seq();
        if (sp == k) {
            res.setpoint_even = b->slave().hand().digit(0).strain_age <= period;
            res.named_seq = b->slave().link().peer_seq();
        }
        if (sp >= 0 && k == sp + 1 && !res.setpoint_even) res.named_seq = b->slave().link().peer_seq();
        if (res.first[static_cast<std::size_t>(HapticStage::kFalconForce)] >= 0) {
            res.lineage = b->master().falcon_io().lineage();
            break;
        }
    }
    const int grip = res.first[static_cast<std::size_t>(HapticStage::kGripSample)];
    const int force = res.first[static_cast<std::size_t>(HapticStage::kFalconForce)];
    if (grip < 0 || force < 0) {
        res.error = "the force to the Falcon did not change within max_ticks of the step";
        return res;
    }
    res.delay_ticks = force - grip;
    if (res.lineage.grip == 0) {
        res.error = "the force that changed carries no lineage";
        return res;
    }
    res.lineage_grip_tick = static_cast<int>((res.lineage.grip - res.step_at) / period);
    res.lineage_ticks = static_cast<int>(res.lineage.total / period);
    if (res.lineage.total % period != 0) {
        res.error = "the lineage delay is not whole ticks in lockstep";
        return res;
    }
    res.ok = true;
    return res;
}

}  // namespace teleop::world
