#include "tools/bench-link/app_ticks.hpp"

#include <ctime>
#include <memory>
#include <unistd.h>

#include "ipc/link/auth.hpp"
#include "ipc/link/memory_link.hpp"
#include "rt/app/master_app.hpp"
#include "rt/app/slave_app.hpp"
#include "rt/config/config.hpp"
#include "rt/lockstep_runner.hpp"

namespace teleop::bench {
namespace {

double now_us() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e6 * static_cast<double>(ts.tv_sec) + 1e-3 * static_cast<double>(ts.tv_nsec);
}

// Times the wrapped step into *acc (and *device when it is the box's device loop).
struct Timed final : rt::Step {
    rt::Step* inner;
    double* acc;
    double* device;
    Timed(rt::Step* s, double* a, double* d) : inner(s), acc(a), device(d) {}
    void step(rt::Nanos now) noexcept override {
        const double t0 = now_us();
        inner->step(now);
        const double dt = now_us() - t0;
        *acc += dt;
        if (device) *device += dt;
    }
};

struct Wire final : rt::Step {
    link::MemoryLink* w;
    explicit Wire(link::MemoryLink* l) : w(l) {}
    void step(rt::Nanos now) noexcept override { w->advance(now); }
};

std::string config(const char* role, const std::string& key, const char* emulation) {
    const bool m = role[0] == 'm';
    return std::string("role = \"") + role + "\"\n[devices]\n" + (m ? "falcon" : "hand") +
           " = \"emulated\"\n[link]\npeer = \"127.0.0.1\"\npeer_port = " + (m ? "2" : "1") +
           "\nbind = \"127.0.0.1\"\nbind_port = " + (m ? "1" : "2") + "\nkey_file = \"" + key +
           "\"\n[rt]\npolicy = \"best_effort\"\n[control.contact]\nfilter_window = 20\noff_torque = 0.01\n"
           "[control.precontact]\ncontact_lost_grace_s = 0.15\n[emulation]\n" + emulation + "\n";
}

}  // namespace

bool app_ticks(double seconds, AppTicks* out, std::string* error) {
    char dir[] = "/tmp/bench-link-XXXXXX";
    if (mkdtemp(dir) == nullptr) { *error = "mkdtemp failed"; return false; }
    const std::string key = std::string(dir) + "/link.key";
    if (!link::write_key_file(key, error)) return false;
    config::TeleopConfig mc, sc;
    if (!config::parse_config(config("master", key, "operator = \"exp2\"\ntrials = 4"), "master", &mc, error) ||
        !config::parse_config(config("slave", key, "objects = [\"plush_doll\", \"ocean_ball\", \"tennis_ball\", \"toy_egg\"]"),
                              "slave", &sc, error))
        return false;
    link::MemoryLink wire(7, link::PeerAddr{0x7F000001, 1}, link::PeerAddr{0x7F000001, 2});
    app::MasterOptions mo;
    mo.datagram = &wire.a();
    mo.nonce_seed = 11;
    app::SlaveOptions so;
    so.datagram = &wire.b();
    so.nonce_seed = 22;
    auto master = app::MasterApp::create(mc, mo, error);
    auto slave = master ? app::SlaveApp::create(sc, so, error) : nullptr;
    if (!master || !slave) return false;
    if (*error = slave->start(); !error->empty()) return false;
    if (*error = master->start(); !error->empty()) return false;

    double m_acc = 0, s_acc = 0, m_dev = 0, s_dev = 0;
    std::vector<std::unique_ptr<Timed>> timed;
    rt::LockstepRunner runner(42);
    bool first = true;
    for (const app::LoopSpec& l : slave->loops()) {
        timed.push_back(std::make_unique<Timed>(l.step, &s_acc, first ? &s_dev : nullptr));
        runner.add(*timed.back(), l.period, 0, l.priority, l.name);
        first = false;
    }
    first = true;
    for (const app::LoopSpec& l : master->loops()) {
        timed.push_back(std::make_unique<Timed>(l.step, &m_acc, first ? &m_dev : nullptr));
        runner.add(*timed.back(), l.period, 0, l.priority, l.name);
        first = false;
    }
    Wire w(&wire);
    runner.add(w, rt::kMillisecond, 0, 100, "wire");
    const int ticks = static_cast<int>(seconds * 1000);
    for (int i = 0; i < ticks; ++i) {
        m_acc = s_acc = m_dev = s_dev = 0;
        runner.run_for(rt::kMillisecond);
        out->master_us.push_back(m_acc);
        out->slave_us.push_back(s_acc);
        out->master_device_us.push_back(m_dev);
        out->slave_device_us.push_back(s_dev);
    }
    unlink(key.c_str());
    rmdir(dir);
    return true;
}

}  // namespace teleop::bench
