// Both boxes in one process, in virtual time: each box's emulated world (devices, the scripted
// operator, the experimenter) and the product application built on it from real config text,
// joined by the in-memory faulty link. The
// system suites and the benchmarks give its loops to a LockstepRunner: the same steps teleopd runs
// on the real-time runner, thousands of ticks in milliseconds.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ipc/link/memory_link.hpp"
#include "rt/lockstep_runner.hpp"
#include "rt/loop_config.hpp"
#include "rt/app/master_app.hpp"
#include "rt/app/slave_app.hpp"
#include "rt/world/master_world.hpp"
#include "rt/world/slave_world.hpp"

namespace teleop::world {

using app::MasterApp;
using app::SlaveApp;

struct RigSpec {
    std::string objects = R"(["tennis-ball"])";  // the slave's emulation.objects
    std::string objects_file;                    // its emulation.objects_file (tests: test::objects_file())
    int trials = 1;                              // the scripted operator's emulation.trials
    std::string master_extra, slave_extra;       // more TOML for each box's config
    unsigned seed = 1;                           // emulation.seed of both boxes (sensor noise)
    // Applied to the master's parsed config before the master is built: a test can give it values
    // the parser would refuse (the slave must stay safe whatever the master runs with).
    std::function<void(config::TeleopConfig&)> edit_master;
    std::function<void(config::TeleopConfig&)> edit_slave;  // the same for the slave (a bench's estimator)
    DemoOperatorConfig demo;                     // the scripted operator's manner, its trial plan and squeezes
};

// What a run cost: virtual time simulated and the calling thread's CPU time.
struct RigRunStats {
    bool finished = false;  // the scripted operator did every trial
    double simulated_s = 0.0, cpu_s = 0.0;
    double speed() const noexcept { return cpu_s > 0 ? simulated_s / cpu_s : 0.0; }  // simulated s per CPU s
};

class LockstepRig {
public:
    LockstepRig();
    ~LockstepRig();
    // Start-up: a key in a scratch directory, both configs, both apps and their devices.
    bool build(const RigSpec& spec, std::string* error);

    // Each box's loops, its world first in the device loop.
    std::vector<rt::StepLoop> slave_loops() { return slave_world_->loops(slave_->loops()); }
    std::vector<rt::StepLoop> master_loops() { return master_world_->loops(master_->loops()); }
    rt::StepLoop wire_loop() {  // before the boxes
        rt::StepLoop l;
        l.step = &wire_step_;
        l.config.name = "wire";
        l.config.priority = 100;
        return l;
    }

    link::MemoryLink& wire() noexcept { return wire_; }
    MasterApp& master() noexcept { return *master_; }
    SlaveApp& slave() noexcept { return *slave_; }
    MasterWorld& master_world() noexcept { return *master_world_; }
    SlaveWorld& slave_world() noexcept { return *slave_world_; }
    // The scripted operator (the rig's master always has one).
    const DemoOperator& demo() const noexcept { return *master_world_->demo(); }
    DemoOperator& demo() noexcept { return *master_world_->demo(); }

    // Start-up: the wire and both boxes' loops on `runner`, in the order the suites use.
    void add_loops(rt::LockstepRunner& runner);
    // Runs `runner` (add_loops done) until the operator finished or `limit` of virtual time
    // passed, in chunks of `chunk`. After each chunk in which a trial finished, `after_trial(i,
    // demo)` runs with the trial's index: it may set the next trials' plans (DemoOperator::set_plan;
    // the operator starts trial i + 1 at least 0.2 s after trial i ended, so with chunks up to
    // 100 ms the plan is in time). One thread; nothing else may step the runner meanwhile.
    // With until_trials > 0 it also stops once that many trials are done (a session that
    // decides each trial after the last: teleop-experiment's SessionRig).
    RigRunStats run(rt::LockstepRunner& runner, rt::Nanos limit,
                    const std::function<void(int, DemoOperator&)>& after_trial = {},
                    rt::Nanos chunk = 10 * rt::kMillisecond, int until_trials = 0);

    // One box's config for the rig (the in-memory link's addresses, best-effort RT, emulated devices).
    static std::string config_text(const char* role, const std::string& key, const std::string& extra);
    // The link key both boxes use (a test's own endpoint can speak for one of them).
    const std::string& key_path() const noexcept { return key_; }

private:
    struct WireStep final : rt::Step {
        link::MemoryLink* w;
        explicit WireStep(link::MemoryLink* l) : w(l) {}
        void step(rt::Nanos now) noexcept override { w->advance(now); }
    };
    std::string dir_, key_;
    link::MemoryLink wire_;
    WireStep wire_step_{&wire_};
    std::unique_ptr<MasterWorld> master_world_;
    std::unique_ptr<SlaveWorld> slave_world_;
    std::unique_ptr<MasterApp> master_;
    std::unique_ptr<SlaveApp> slave_;
};

}  // namespace teleop::world
