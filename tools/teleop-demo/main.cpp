// teleop-demo (`make demo`): the simulated rig as on the two rig computers. The slave (emulated
// BarrettHand holding the paper's Exp. 2 objects) and the master (emulated Falcon, its grip moved
// by the scripted operator) run as two teleopd processes over UDP on 127.0.0.1; teleop-telemetry
// records both segments as CSV. For each object: pre-contact, K_s, k_p (Eq. 14), three squeezes.
// Prints the table and the link and loop statistics, writes CSV, CAN log and PNG plots under
// build/demo/, and exits 0 only if every stage worked.
#include <chrono>
#include <climits>
#include <ctime>
#include <csignal>
#include <cstdio>
#include <algorithm>
#include <fstream>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include "ipc/link/auth.hpp"
#include "ipc/telemetry_reader.hpp"
#include "rt/config/config.hpp"
#include "tools/common/child.hpp"
#include "rt/world/ks_calibration.hpp"
#include "tools/teleop-demo/report.hpp"
#include "rt/version.hpp"

using namespace teleop;

namespace {

std::string g_root;  // the checkout: build/bin/teleop-demo -> ../..

std::string path(const std::string& rel) { return g_root + "/" + rel; }

int failures = 0;
std::chrono::steady_clock::time_point g_t0;
// Each stage with the wall time since the start: where make demo's time goes.
void stage(bool ok, const std::string& what) {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - g_t0).count();
    std::printf("%s %s [%.0f s]\n", ok ? "ok  " : "FAIL", what.c_str(), t);
    if (!ok) ++failures;
}

std::size_t lines_of(const std::string& file) {
    std::ifstream in(file);
    std::size_t n = 0;
    for (std::string l; std::getline(in, l);) ++n;
    return n;
}

void print_matching(const std::string& file) {
    std::ifstream in(file);
    for (std::string l; std::getline(in, l);)
        for (const char* p : {"loop ", "link", "hand:", "falcon:"})
            if (l.rfind(p, 0) == 0) std::printf("  %s\n", l.c_str());
}

// tools::wait_for_segment sees the file once it exists; the recorder needs its header written
// (teleop-telemetry refuses a segment with no magic yet), so wait for a segment that opens.
bool segment_ready(const std::string& name, double timeout_s, const tools::Child& owner) {
    if (!tools::wait_for_segment(name, timeout_s, owner)) return false;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
        if (ipc::SegmentReader::open(name)) return true;
        usleep(10000);
    }
    return false;
}

// Every `every`-th sample of a telemetry CSV (its header kept): what the plots are drawn from, so
// gnuplot reads 100 Hz instead of the loops' 1 kHz (the full CSV stays for analysis).
bool decimate(const std::string& in_path, const std::string& out_path, int every) {
    std::ifstream in(in_path);
    std::ofstream out(out_path);
    std::string l;
    if (!std::getline(in, l)) return false;
    out << l << "\n";
    for (long i = 0; std::getline(in, l); ++i)
        if (i % every == 0) out << l << "\n";
    return static_cast<bool>(out);
}

bool plot(const std::string& csv, const std::string& png, const std::string& y, const std::string& y2,
          const std::string& title) {
    std::string err;
    std::vector<std::string> a = {path("build/bin/teleop-plot"), "--csv", csv, "--out", png, "--y", y, "--title", title};
    if (!y2.empty()) { a.push_back("--y2"); a.push_back(y2); }
    tools::Child c = tools::spawn("teleop-plot", a, path("build/demo/plot.log"), &err);
    return c.pid > 0 && tools::wait_for(c, 60) && c.status == 0 && lines_of(png) > 0;
}

// --calibrate [--config FILE] [--dry-run]: the K_s scale from the pre-contacts on the config's
// objects (each name once, in order), written into FILE's [control.mapping] (docs/mapping.md).
int calibrate(int argc, char** argv) {
    std::string cfg_path = path("tools/deploy/demo-slave.toml");
    bool dry = false;
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--config" && i + 1 < argc) cfg_path = argv[++i];
        else if (a == "--dry-run") dry = true;
        else {
            std::fprintf(stderr, "usage: teleop-demo --calibrate [--config SLAVE.toml] [--dry-run]\n");
            return 64;
        }
    }
    config::TeleopConfig sc;
    std::string err;
    if (!config::load_config(cfg_path, &sc, &err)) { std::fprintf(stderr, "%s\n", err.c_str()); return 2; }
    std::vector<std::string> objects;
    for (const std::string& o : sc.emulation.objects)
        if (std::find(objects.begin(), objects.end(), o) == objects.end()) objects.push_back(o);
    if (objects.empty()) { std::fprintf(stderr, "%s: no emulation.objects to calibrate on\n", cfg_path.c_str()); return 2; }
    char date[16];
    const std::time_t now = std::time(nullptr);
    std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
    world::Calibration c;
    if (!world::run_calibration(sc, objects, date, &c, &err)) { std::fprintf(stderr, "%s\n", err.c_str()); return 1; }
    for (std::size_t i = 0; i < objects.size(); ++i)
        std::printf("%-16s K_s %.4f (SI) -> %.1f (paper, new scale)\n", objects[i].c_str(), c.ks_si[i], c.ks_si[i] * c.ks_paper_per_si);
    std::printf("median %.4f -> ks_paper_per_si = %.6g (was %.6g)\n", c.median_si, c.ks_paper_per_si, sc.control.mapping.ks_paper_per_si);
    if (dry) return 0;
    std::string text;
    {
        std::ifstream in(cfg_path);
        for (std::string l; std::getline(in, l);) text += l + "\n";
    }
    std::ofstream o(cfg_path);
    o << world::with_calibration(text, c);
    if (!o) { std::fprintf(stderr, "cannot write %s\n", cfg_path.c_str()); return 1; }
    std::printf("wrote %s [control.mapping]\n", cfg_path.c_str());
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    if (teleop::answered_help_or_version(argc, argv, "teleop-demo", "usage: teleop-demo\n  the simulated rig on this host: slave and master teleopd over UDP on 127.0.0.1 with the scripted\n  operator of Exp. 2, then telemetry CSVs, plots and the trial table in build/demo/ (make demo)\n")) return 0;
    const auto t0 = std::chrono::steady_clock::now();
    g_t0 = t0;
    char exe[PATH_MAX] = {};
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    g_root = std::string(exe, n > 0 ? static_cast<std::size_t>(n) : 0);
    for (int i = 0; i < 3; ++i) g_root = g_root.substr(0, g_root.rfind('/'));  // bin, build, checkout
    if (argc > 1 && std::string(argv[1]) == "--calibrate") return calibrate(argc, argv);
    const std::string out = path("build/demo");
    mkdir(out.c_str(), 0755);
    for (const char* f : {"can.log", "trials.csv", "slave.csv", "master.csv"}) unlink((out + "/" + f).c_str());

    std::string err;
    const std::string key = out + "/link.key";
    struct stat st{};
    if (stat(key.c_str(), &st) != 0 && !link::write_key_file(key, &err)) { std::fprintf(stderr, "%s\n", err.c_str()); return 1; }
    config::TeleopConfig sc, mc;
    const std::string scfg = path("tools/deploy/demo-slave.toml"), mcfg = path("tools/deploy/demo-master.toml");
    stage(config::load_config(scfg, &sc, &err) && config::load_config(mcfg, &mc, &err), "configs " + scfg + ", " + mcfg + (err.empty() ? "" : ": " + err));
    if (failures) return 1;

    const std::string teleopd = path("build/bin/teleopd"), tele = path("build/bin/teleop-telemetry");
    tools::Child slave = tools::spawn("slave", {teleopd, "--config", scfg, "--duration", "130"}, out + "/slave.log", &err);
    stage(slave.pid > 0 && segment_ready(sc.telemetry_name, 20, slave), "slave teleopd up (emulated hand homed, streaming)");
    tools::Child rec_s = tools::spawn("recorder", {tele, "--csv", sc.telemetry_name, "--channel", "slave", "--from-oldest"},
                                    out + "/slave.csv", &err);
    tools::Child master = tools::spawn("master", {teleopd, "--config", mcfg, "--duration", "120", "--results", out + "/trials.csv"},
                                     out + "/master.log", &err);
    stage(master.pid > 0 && segment_ready(mc.telemetry_name, 20, master), "master teleopd up (emulated Falcon)");
    tools::Child rec_m = tools::spawn("recorder", {tele, "--csv", mc.telemetry_name, "--channel", "master", "--from-oldest"},
                                    out + "/master.csv", &err);
    std::printf("     running the scripted operator over %zu objects ...\n", sc.emulation.objects.size());
    std::fflush(stdout);

    const bool master_done = tools::wait_for(master, 125);
    if (!master_done) { tools::signal(master, SIGINT); tools::wait_for(master, 5); }
    stage(master_done && master.status == 0, "master finished the trials (exit " + std::to_string(master.status) + ")");
    tools::signal(slave, SIGINT);
    const bool slave_done = tools::wait_for(slave, 10);
    stage(slave_done && slave.status == 0, "slave stopped safely on SIGINT (exit " + std::to_string(slave.status) + ")");
    for (tools::Child* r : {&rec_s, &rec_m}) { tools::signal(*r, SIGINT); tools::wait_for(*r, 5); }

    std::vector<demo::TrialRow> rows;
    const bool have = demo::read_trials(out + "/trials.csv", &rows, &err);
    stage(have && rows.size() == static_cast<std::size_t>(mc.emulation.trials), "trial results " + out + "/trials.csv" + (have ? "" : ": " + err));
    if (have) stage(demo::print_table(stdout, sc, mc, rows, 0.10) == 0, "every trial: variable (pre-contact set k_p, K_s within 10%) and constant, 3 squeezes each");

    std::printf("\nslave:\n");
    print_matching(out + "/slave.log");
    std::printf("master:\n");
    print_matching(out + "/master.log");
    std::printf("\n");
    stage(lines_of(out + "/slave.csv") > 1000 && lines_of(out + "/master.csv") > 1000,
          "telemetry recorded: " + out + "/slave.csv, " + out + "/master.csv");
    stage(lines_of(out + "/can.log") > 1000, "CAN log " + out + "/can.log (" + std::to_string(lines_of(out + "/can.log")) + " frames)");
    const std::string sp = out + "/slave_100hz.csv", mp = out + "/master_100hz.csv";
    bool plots = decimate(out + "/slave.csv", sp, 10) && decimate(out + "/master.csv", mp, 10);
    plots = plot(sp, out + "/slave_forces.png", "f1,f2,f3", "ks_paper", "slave: finger forces F_si [N], K_s (paper scale)") && plots;
    plots = plot(sp, out + "/slave_angles.png", "q1,q2,q3,target1,target2,target3", "", "slave: joint angles and set-points [rad]") && plots;
    plots = plot(mp, out + "/master_grip.png", "grip_z", "f_m", "master: grip z [m], feedback force F_m [N]") && plots;
    plots = plot(mp, out + "/master_kp.png", "k_p_deg_per_m", "ks_paper", "master: k_p [deg/m], K_s (paper scale)") && plots;
    stage(plots, "plots " + out + "/{slave_forces,slave_angles,master_grip,master_kp}.png (from the 100 Hz copies *_100hz.csv)");
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%s (%.0f s)\n", failures == 0 ? "demo: every stage worked" : "demo: FAILED", took);
    return failures == 0 ? 0 : 1;
}
