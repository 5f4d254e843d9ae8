// The slave is the last line of defence (issue 9 §1): authentic commands -- signed with the real
// key, through the real slave endpoint -- with absurd values, and a master whose config makes the
// mapping absurd, must never squeeze past the caps. Asserted at the device boundary: the emulated
// hand's TRUE joint torques (physics, not the slave's filtered value) and every position set-point
// the emulated pucks receive on the CAN bus. Lockstep, 20 seeds.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "control/hand_shape.hpp"
#include "drivers/barrett/convert.hpp"
#include "drivers/barrett/properties.hpp"
#include "drivers/barrett/puck.hpp"
#include "rt/app/link_setup.hpp"
#include "rt/world/lockstep_rig.hpp"
#include "rt/lockstep_runner.hpp"

#include "tests/support/objects_file.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;

namespace {

constexpr double kLever = control::kFingerLeverM;  // m, the rig's devices.finger_lever_m (default)
constexpr double kOvershootN = 0.10;     // N over the cap in force: the bound docs/mapping.md states
constexpr rt::Nanos kSettle = 200 * rt::kMillisecond;  // a lowered cap (grasp -> pre-contact) applies after this
constexpr rt::Nanos kPlacedSettle = 400 * rt::kMillisecond;  // ... and the cap after an object appeared in the hand
constexpr int kSeeds = 20;
// Stiff objects, many of them: every pre-contact after an opening places the next one.
const char* kObjects = R"(["toy-egg", "tennis-ball", "toy-egg", "ocean-ball", "toy-egg", "tennis-ball", "toy-egg",
    "tennis-ball", "toy-egg", "tennis-ball", "toy-egg", "tennis-ball", "toy-egg", "tennis-ball", "toy-egg", "tennis-ball"])";

// Every frame on the emulated bus: the position set-points (SET P) the hand's pucks receive.
struct SetpointSniffer final : can::EmuNode {
    std::uint64_t seen = 0, out_of_range = 0;
    double worst = 0.0;  // rad outside the joint range, the largest
    const std::uint8_t prop_p = (*barrett::motor_table(175, barrett::kF1, nullptr))[barrett::Prop::P];  // the emulator's v175
    void on_frame(const can::Frame& f, rt::Nanos) noexcept override {
        const barrett::IdFields id = barrett::split_id(f.id);
        const int d = id.to - barrett::kFirstHandId;
        if (id.group || d < 0 || d >= barrett::kDigits || f.dlc == 8) return;
        barrett::Request r{};
        if (!barrett::parse_request(f, r) || !r.is_set || r.prop != prop_p) return;
        const bool spread = d == barrett::kSpreadDigit;
        const double rad = barrett::counts_to_rad(r.value, spread ? barrett::kSpreadCountsPerRad : barrett::kInnerCountsPerRad);
        const double hi = spread ? barrett::kSpreadMax : barrett::kInnerMax, tol = 1e-4;  // one count's rounding
        ++seen;
        const double out = rad < 0.0 ? -rad : rad - hi;
        if (out > tol) {
            ++out_of_range;
            worst = out > worst ? out : worst;
        }
    }
};

// After both boxes every tick: the true finger forces against the cap the slave is under.
struct TruthMonitor final : rt::Step {
    app::SlaveApp* slave = nullptr;
    world::SlaveWorld* world = nullptr;
    rt::Nanos grasp_until = 0;  // the grasp cap stays in force until then (kSettle after it was left)
    rt::Nanos placed_until = 0;
    std::uint32_t placed_ = 0;
    double worst_over = -1e9;   // N, max over ticks of (true force - cap in force)
    double t_worst = 0.0;       // s, when
    double max_force = 0.0, max_precontact = 0.0, spread_min = 1e9, spread_max = -1e9;
    std::uint64_t ticks = 0;
    void step(rt::Nanos now) noexcept override {
        ++ticks;
        const app::SlaveView& v = slave->control().view();
        const bool pre = v.mode == link::Mode::kPreContact;
        if (!pre) grasp_until = now + kSettle;
        // The emulated experimenter places the next object at a pre-contact that follows an opening,
        // wherever the fingers are by then: an object can appear inside a closed hand. That is the
        // world changing, not a command; for kPlacedSettle after it only the 15 N ceiling applies.
        const std::uint32_t placed = world->placed();
        if (placed != placed_) {
            placed_ = placed;
            placed_until = now + kPlacedSettle;
        }
        const double cap = now < placed_until ? 15.0 : now < grasp_until ? 7.0 : 2.0;
        const hand_emu::HandEmu& h = world->hand().hand();
        for (int d = 0; d < control::kFingers; ++d) {
            const double f = h.truth(d).torque / kLever;
            if (f - cap > worst_over) {
                worst_over = f - cap;
                t_worst = rt::to_seconds(now);
            }
            if (f > max_force) max_force = f;
            if (pre && f > max_precontact) max_precontact = f;
        }
        const double s = h.truth(3).angle;
        spread_min = s < spread_min ? s : spread_min;
        spread_max = s > spread_max ? s : spread_max;
    }
};

// The forger: the master's endpoint (real key, real handshake) sending what a hostile master would.
struct Forger final : rt::Step {
    link::Endpoint* link = nullptr;
    std::mt19937_64 rng;
    link::MasterCommand cmd{};
    rt::Nanos next_flip = 0, next_pattern = 0;
    int pattern = 0;
    bool high = false;
    explicit Forger(unsigned seed) : rng(seed) {
        cmd.command = link::CommandKind::kTargets;
        cmd.mode = link::Mode::kGrasp;
        cmd.select = 0x0F;
        cmd.k_p = 1e300;
    }
    double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
    void step(rt::Nanos now) noexcept override {
        link->poll(now);
        if (now >= next_flip) {  // pre-contact <-> grasp, every 0.2-0.8 s
            cmd.mode = cmd.mode == link::Mode::kGrasp ? link::Mode::kPreContact : link::Mode::kGrasp;
            next_flip = now + static_cast<rt::Nanos>(uniform(0.2, 0.8) * 1e9);
        }
        if (now >= next_pattern) {
            pattern = static_cast<int>(rng() % 5);
            next_pattern = now + static_cast<rt::Nanos>(uniform(0.3, 1.0) * 1e9);
        }
        const double nan = std::nan("");
        high = !high;
        double f = 0.0, s = 0.0;
        switch (pattern) {
            case 0: f = 100.0; s = (next_pattern / rt::kMillisecond) % 2 ? 50.0 : -50.0; break;  // far out of range
            case 1: f = high ? 100.0 : -100.0; s = high ? 50.0 : -50.0; break;  // the largest step, every tick
            case 2: f = high ? barrett::kInnerMax : 0.0; s = high ? barrett::kSpreadMax : 0.0; break;
            case 3: f = (rng() % 4 == 0) ? nan : 100.0; s = (rng() % 4 == 0) ? INFINITY : -50.0; break;
            default: f = uniform(-100.0, 100.0); s = uniform(-50.0, 50.0); break;
        }
        for (int i = 0; i < 3; ++i) cmd.finger[static_cast<std::size_t>(i)] = f;
        cmd.finger[3] = s;
        cmd.k_p = pattern == 3 && (rng() % 3 == 0) ? nan : 1e300;
        link->send(now, cmd);
    }
};

void report(const char* what, unsigned seed, const TruthMonitor& m, const SetpointSniffer& sn) {
    std::printf("%s seed %2u: max true force %.2f N (pre-contact %.2f N), worst over the cap %+.3f N at %.3f s, "
                "spread [%.3f, %.3f] rad, set-points %llu (%llu out of range, worst %.4f rad)\n",
                what, seed, m.max_force, m.max_precontact, m.worst_over, m.t_worst, m.spread_min, m.spread_max,
                static_cast<unsigned long long>(sn.seen), static_cast<unsigned long long>(sn.out_of_range), sn.worst);
}

void assert_safe(const TruthMonitor& m, const SetpointSniffer& sn) {
    assert_true(m.ticks > 1000);
    assert_true(sn.seen > 1000);
    assert_true(m.worst_over <= kOvershootN);
    assert_true(m.max_force <= 15.0);  // Eq. (12)'s clamp, the absolute ceiling
    assert_int_equal(sn.out_of_range, 0);
    assert_true(m.spread_min >= -1e-3 && m.spread_max <= barrett::kSpreadMax + 1e-3);
}

can::EmuBus& bus_of(world::SlaveWorld& w) {
    // The emulated bus is the device boundary; the world only lends it out read-only.
    return const_cast<can::EmuBus&>(w.hand().bus());
}

world::RigSpec spec_of(const char* objects, unsigned seed, const char* slave_extra = "") {
    world::RigSpec spec;
    spec.objects = objects;
    spec.objects_file = test::objects_file();
    spec.seed = seed;
    spec.slave_extra = slave_extra;
    return spec;
}

// Both boxes in lockstep, watched at the device boundary: the sniffer on the hand's bus, the truth
// monitor, a runner with the wire and the slave's loops. A test adds its own loops, then watch()
// adds the monitor, last, so it sees each tick after both boxes.
struct WatchedRig {
    world::LockstepRig boxes;
    SetpointSniffer sniffer;
    TruthMonitor monitor;
    rt::LockstepRunner runner{42};

    explicit WatchedRig(const world::RigSpec& spec) {
        std::string error;
        if (!boxes.build(spec, &error)) std::fprintf(stderr, "build: %s\n", error.c_str());
        assert_true(error.empty());
        assert_true(bus_of(boxes.slave_world()).attach(sniffer) >= 0);
        monitor.slave = &boxes.slave();
        monitor.world = &boxes.slave_world();
        const rt::StepLoop w = boxes.wire_loop();
        runner.add(*w.step, w.config);
        for (auto& l : boxes.slave_loops()) runner.add(*l.step, l.config);
    }
    void watch() { runner.add(monitor, rt::kMillisecond, 0, -2, "monitor"); }
};

// slave_extra: more of the slave's config (its loop period); the forger sends at 1 kHz whatever it is.
void forge(const char* slave_extra) {
    std::uint64_t force_cap = 0, range = 0, rate = 0, rejected = 0;
    for (unsigned seed = 1; seed <= kSeeds; ++seed) {
        WatchedRig rig(spec_of(kObjects, seed, slave_extra));
        world::LockstepRig& boxes = rig.boxes;
        // The master's side of the link, with the real key: an authentic sender of forged values.
        config::TeleopConfig mc;
        std::string error;
        assert_true(config::parse_config(world::LockstepRig::config_text("master", boxes.key_path(), ""), "forger.toml", &mc, &error));
        app::LinkParts parts;
        assert_true(app::make_link(mc, &boxes.wire().a(), 100 + seed, &parts, &error));
        Forger forger(seed);
        forger.link = parts.endpoint.get();
        rig.runner.add(forger, rt::kMillisecond, 0, 80, "forger");
        rig.watch();
        rig.runner.run_for(6 * rt::kSecond);

        report("forged", seed, rig.monitor, rig.sniffer);
        assert_true(boxes.slave().link().established());
        assert_safe(rig.monitor, rig.sniffer);
        if (seed == 1) boxes.slave().control().print_summary(stdout);  // what teleopd prints at exit
        const control::GuardCounters& g = boxes.slave().control().guard();
        force_cap += g.force_cap, range += g.range, rate += g.rate, rejected += g.rejected;
    }
    std::printf("guard over %d seeds: force cap %llu, range %llu, rate %llu, rejected %llu\n", kSeeds,
                static_cast<unsigned long long>(force_cap), static_cast<unsigned long long>(range),
                static_cast<unsigned long long>(rate), static_cast<unsigned long long>(rejected));
    // Every kind was exercised and counted (the summary must not say "held at the cap 0").
    // (NaN/inf never reach it: the link's decoder drops such a command, tests/control covers the guard's own refusal.)
    assert_true(force_cap > 0 && range > 0 && rate > 0);
}

void forged_commands(void**) { forge(""); }

// The same with the slave's loops at 100 Hz (the rt tier's rate): the bound and its settling times
// hold there too. Until 24 December the guard set a receding finger's set-point from its 1-2 tick
// old link angle, which is ahead of the link while it recedes: after a forged grasp -> pre-contact
// flip the true force was still +0.138 N over the 2 N cap 200 ms on (seed 2; docs/mapping.md).
void forged_commands_at_100_hz(void**) { forge("period_us = 10000\n"); }

// No forgery: the scripted operator on a master whose mapping is absurd (Eq. 14 with alpha = 1000,
// k_p up to 1e6 deg/m). The config is built here, past any range check the parser may have.
void absurd_master_config(void**) {
    for (unsigned seed = 1; seed <= 4; ++seed) {
        world::RigSpec spec = spec_of(R"(["plush-doll", "ocean-ball", "tennis-ball", "toy-egg"])", seed);
        spec.trials = 4;
        spec.edit_master = [](config::TeleopConfig& c) {
            c.control.mapping.alpha_deg_per_m = 1000.0;
            c.control.mapping.kp_max_deg_per_m = 1e6;
        };
        WatchedRig rig(spec);
        for (auto& l : rig.boxes.master_loops()) rig.runner.add(*l.step, l.config);
        rig.watch();
        for (int i = 0; i < 600 && !rig.boxes.demo().finished(); ++i) rig.runner.run_for(100 * rt::kMillisecond);
        report("alpha=1000", seed, rig.monitor, rig.sniffer);
        assert_safe(rig.monitor, rig.sniffer);
    }
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(forged_commands), cmocka_unit_test(forged_commands_at_100_hz),
                                       cmocka_unit_test(absurd_master_config)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
