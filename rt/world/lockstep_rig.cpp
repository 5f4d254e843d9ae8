#include "rt/world/lockstep_rig.hpp"

#include <cstdlib>
#include <ctime>
#include <unistd.h>

#include "ipc/link/auth.hpp"
#include "rt/config/config.hpp"

namespace teleop::world {

LockstepRig::LockstepRig() : wire_(7, link::PeerAddr{0x7F000001, 1}, link::PeerAddr{0x7F000001, 2}) {}

LockstepRig::~LockstepRig() {
    if (!key_.empty()) unlink(key_.c_str());
    if (!dir_.empty()) rmdir(dir_.c_str());
}

std::string LockstepRig::config_text(const char* role, const std::string& key, const std::string& extra) {
    const bool m = role[0] == 'm';
    return std::string("role = \"") + role + "\"\n[devices]\n" + (m ? "falcon" : "hand") +
           " = \"emulated\"\n[link]\npeer = \"127.0.0.1\"\npeer_port = " + (m ? "2" : "1") +
           "\nbind = \"127.0.0.1\"\nbind_port = " + (m ? "1" : "2") + "\nkey_file = \"" + key +
           "\"\n[rt]\npolicy = \"best_effort\"\n" + extra;
}

bool LockstepRig::build(const RigSpec& spec, std::string* error) {
    char dir[] = "/tmp/teleop-rig-XXXXXX";
    if (mkdtemp(dir) == nullptr) {
        *error = "cannot make a scratch directory in /tmp";
        return false;
    }
    dir_ = dir;
    key_ = dir_ + "/link.key";
    if (!link::write_key_file(key_, error)) return false;
    config::TeleopConfig mc, sc;
    const std::string seed = "seed = " + std::to_string(spec.seed) + "\n";
    const std::string me = spec.master_extra + "\n[emulation]\noperator = \"exp2\"\ntrials = " + std::to_string(spec.trials) + "\n" + seed;
    const std::string se = spec.slave_extra + "\n[emulation]\nobjects = " + spec.objects + "\nobjects_file = \"" +
                           spec.objects_file + "\"\n" + seed;
    if (!config::parse_config(config_text("master", key_, me), "master.toml", &mc, error)) return false;
    if (!config::parse_config(config_text("slave", key_, se), "slave.toml", &sc, error)) return false;
    if (spec.edit_master) spec.edit_master(mc);
    if (spec.edit_slave) spec.edit_slave(sc);
    master_world_ = MasterWorld::create(mc, spec.demo, error);
    if (!master_world_) return false;
    slave_world_ = SlaveWorld::create(sc, error);
    if (!slave_world_) return false;
    app::MasterOptions mo = master_world_->options();
    mo.datagram = &wire_.a();
    mo.nonce_seed = 11;
    app::SlaveOptions so = slave_world_->options();
    so.datagram = &wire_.b();
    so.nonce_seed = 22;
    master_ = MasterApp::create(mc, mo, error);
    if (!master_) return false;
    slave_ = SlaveApp::create(sc, so, error);
    if (!slave_) return false;
    master_world_->attach(*master_);
    slave_world_->attach(*slave_);
    if (*error = slave_->start(); !error->empty()) return false;
    if (*error = master_->start(); !error->empty()) return false;
    return true;
}

void LockstepRig::add_loops(rt::LockstepRunner& runner) {
    const rt::StepLoop w = wire_loop();
    runner.add(*w.step, w.config);
    for (auto& l : slave_loops()) runner.add(*l.step, l.config);
    for (auto& l : master_loops()) runner.add(*l.step, l.config);
}

namespace {
double thread_cpu_s() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

RigRunStats LockstepRig::run(rt::LockstepRunner& runner, rt::Nanos limit,
                             const std::function<void(int, DemoOperator&)>& after_trial, rt::Nanos chunk,
                             int until_trials) {
    RigRunStats st;
    const double cpu0 = thread_cpu_s();
    const rt::Nanos t0 = runner.clock().now();
    DemoOperator& op = demo();
    int seen = op.trials_done();
    while (!op.finished() && runner.clock().now() - t0 < limit && (until_trials <= 0 || op.trials_done() < until_trials)) {
        runner.run_for(chunk);
        for (; seen < op.trials_done(); ++seen)
            if (after_trial) after_trial(seen, op);
    }
    st.finished = op.finished();
    st.simulated_s = rt::to_seconds(runner.clock().now() - t0);
    st.cpu_s = thread_cpu_s() - cpu0;
    return st;
}

}  // namespace teleop::world
