#include "tools/bench-link/haptic_realtime.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/random.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "ipc/telemetry_reader.hpp"
#include "rt/app/telemetry.hpp"
#include "tests/support/objects_file.hpp"  // the objects file in the source tree, as the suites find it
#include "tools/common/child.hpp"
#include "tests/support/ports.hpp"  // the kernel's pick of two distinct ports, as the suites take them

namespace teleop::bench {
namespace {

bool write_file(const std::string& path, const std::string& text) {
    std::ofstream f(path);
    f << text;
    return static_cast<bool>(f);
}

std::string box_config(const std::string& role, int bind_port, int peer_port, const std::string& dir,
                       const std::string& telemetry) {
    std::string c = "role = \"" + role + "\"\n[devices]\n" +
                    (role == "master" ? "falcon = \"emulated\"\n" : "hand = \"emulated\"\n") +
                    "[link]\npeer = \"127.0.0.1\"\npeer_port = " + std::to_string(peer_port) +
                    "\nbind = \"127.0.0.1\"\nbind_port = " + std::to_string(bind_port) + "\nkey_file = \"" + dir +
                    "/link.key\"\nlost_after = 250\n"  // a development machine's stalls (demo-*.toml)
                    "[rt]\npolicy = \"best_effort\"\nio = { priority = 90, cpu = -1 }\n"
                    "link = { priority = 80, cpu = -1 }\nestimator = { priority = 70, cpu = -1 }\n"
                    "[telemetry]\nname = \"" + telemetry + "\"\n[emulation]\n";
    if (role == "master") return c + "operator = \"exp2\"\ntrials = 1\nconditions = [\"variable\"]\n";
    return c + "objects = [\"tennis-ball\"]\nobjects_file = \"" + test::objects_file() + "\"\n";
}

double pct(std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

struct Stage {
    const char* name;
    double app::MasterSample::*field;
};
constexpr std::array<Stage, 6> kStages{{{"master_control", &app::MasterSample::lineage_master_ms},
                                        {"link", &app::MasterSample::lineage_link_ms},
                                        {"slave_control", &app::MasterSample::lineage_slave_ms},
                                        {"can", &app::MasterSample::lineage_can_ms},
                                        {"slave_report", &app::MasterSample::lineage_report_ms},
                                        {"master_force", &app::MasterSample::lineage_force_ms}}};

}  // namespace

bool print_haptic_delay_realtime(double seconds) {
    char tmpl[] = "/tmp/bench-lineage.XXXXXX";
    if (mkdtemp(tmpl) == nullptr) {
        std::perror("bench-link: mkdtemp");
        return false;
    }
    const std::string dir = tmpl, bin = test::source_tree() + "/build/bin/teleopd";
    std::array<unsigned char, 32> key{};
    if (getrandom(key.data(), key.size(), 0) != static_cast<ssize_t>(key.size())) return false;
    const std::string key_path = dir + "/link.key";
    if (!write_file(key_path, std::string(reinterpret_cast<const char*>(key.data()), key.size())) ||
        chmod(key_path.c_str(), 0600) != 0)
        return false;
    const std::vector<std::uint16_t> ports = test::free_udp_ports(2);
    const int mp = ports.empty() ? -1 : ports[0], sp = ports.empty() ? -1 : ports[1];
    const std::string tag = std::to_string(getpid()), ms = "bench-lineage-m" + tag, ss = "bench-lineage-s" + tag;
    if (mp < 0 || sp < 0 || !write_file(dir + "/master.toml", box_config("master", mp, sp, dir, ms)) ||
        !write_file(dir + "/slave.toml", box_config("slave", sp, mp, dir, ss))) {
        std::fprintf(stderr, "bench-link: haptic realtime: cannot set up %s\n", dir.c_str());
        return false;
    }
    const std::string dur = std::to_string(static_cast<int>(seconds));
    std::string err;
    tools::Child slave = tools::spawn("slave", {bin, "--config", dir + "/slave.toml", "--duration", std::to_string(static_cast<int>(seconds) + 10)},
                                      dir + "/slave.log", &err);
    bool ok = slave.pid > 0 && tools::wait_for_segment(ss, 20, slave);
    tools::Child master;
    if (ok) {
        master = tools::spawn("master", {bin, "--config", dir + "/master.toml", "--duration", dur}, dir + "/master.log", &err);
        ok = master.pid > 0 && tools::wait_for_segment(ms, 20, master);
    }
    // Every tick of the master's control channel (8 s of slots, read every 50 ms): the force
    // falcon-io wrote that ms and the grip sample it reflects, while the fingers touch.
    std::vector<double> total;
    std::array<std::vector<double>, kStages.size()> stage;
    std::uint64_t ticks = 0, lost = 0;
    if (ok) {
        auto reader = ipc::SegmentReader::open(ms);
        for (int i = 0; !reader && i < 100; ++i) {  // the header is written just after the file appears
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
            reader = ipc::SegmentReader::open(ms);
        }
        ok = static_cast<bool>(reader);
        if (ok) {
            auto cursor = reader.value().cursor("master", ipc::ChannelCursor::Start::oldest);
            ok = static_cast<bool>(cursor);
            app::MasterSample s{};
            while (ok && !tools::wait_for(master, 0.05)) {
                while (cursor.value().next(&s) == ipc::ChannelCursor::Poll::sample) {
                    ++ticks;
                    if (s.lineage_grip_ns == 0 || s.link_up == 0 || s.contact == 0) continue;
                    total.push_back(s.lineage_ms);
                    for (std::size_t k = 0; k < kStages.size(); ++k) stage[k].push_back(s.*(kStages[k].field));
                }
            }
            if (ok) lost = cursor.value().lost();
        }
    }
    tools::signal(master, SIGTERM);
    tools::wait_for(master, 10);
    tools::signal(slave, SIGTERM);
    if (!tools::wait_for(slave, 10)) tools::signal(slave, SIGKILL), tools::wait_for(slave, 5);
    if (!ok || total.empty()) {
        std::fprintf(stderr, "bench-link: haptic realtime: %s (logs in %s)\n",
                     ok ? "no force with a lineage while the fingers touched" : "the teleopd pair did not run", dir.c_str());
        return false;
    }
    std::printf("haptic_realtime_ticks: %llu\n", static_cast<unsigned long long>(ticks));
    std::printf("haptic_realtime_samples: %zu\n", total.size());
    std::printf("haptic_realtime_telemetry_lost: %llu\n", static_cast<unsigned long long>(lost));
    std::printf("haptic_delay_ms_p50_realtime: %.3f\n", pct(total, 0.5));
    std::printf("haptic_delay_ms_p99_realtime: %.3f\n", pct(total, 0.99));
    std::printf("haptic_delay_ms_max_realtime: %.3f\n", pct(total, 1.0));
    // each stage: its mean (the means add up to the total's) and its p50/p99/max
    for (std::size_t k = 0; k < kStages.size(); ++k) {
        double sum = 0;
        for (double v : stage[k]) sum += v;
        std::printf("haptic_stage_%s_ms_mean_realtime: %.3f\n", kStages[k].name, sum / static_cast<double>(stage[k].size()));
        std::printf("haptic_stage_%s_ms_p50_realtime: %.3f\n", kStages[k].name, pct(stage[k], 0.5));
        std::printf("haptic_stage_%s_ms_p99_realtime: %.3f\n", kStages[k].name, pct(stage[k], 0.99));
        std::printf("haptic_stage_%s_ms_max_realtime: %.3f\n", kStages[k].name, pct(stage[k], 1.0));
    }
    std::filesystem::remove_all(dir);
    return true;
}

}  // namespace teleop::bench
