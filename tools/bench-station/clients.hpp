// bench-station's clients of the station: five WebSocket clients read by one thread, or five
// headless Chromium instances on the operator page; and one teleop-station with its clients,
// which a phase can stop (SIGSTOP) and resume.
#pragma once

#include <sys/types.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <csignal>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "tests/station/station_rig.hpp"

namespace bench_station {

using station_test::Child;
using station_test::Scratch;
using station_test::Ws;
using station_test::http;
using station_test::json_of;

inline constexpr int kClients = 5;
inline constexpr const char* kChromium = "/usr/bin/chromium";  // Debian's, as test_station_browser uses

// The clients of one phase: WebSocket clients read by one thread, or Chromium processes.
struct Clients {
    std::vector<std::unique_ptr<Ws>> ws;
    std::vector<Child> browsers;
    std::vector<std::string> profiles;  // Chromium's --user-data-dir, tens of MB each: removed at close
    std::atomic<bool> stop{false};
    std::thread reader;

    std::string open(const Scratch& s, int port, bool chromium, const std::string& tag) {
        if (!chromium) {
            for (int i = 0; i < kClients; ++i) {
                ws.push_back(std::make_unique<Ws>());
                if (!ws.back()->open(port)) return "client " + std::to_string(i) + ": no handshake";
            }
            reader = std::thread([this] {
                while (!stop.load())
                    for (auto& c : ws) c->next_text(0.05);
            });
            return "";
        }
        if (access(kChromium, X_OK) != 0) return std::string(kChromium) + ": not installed (apt-get install chromium)";
        for (int i = 0; i < kClients; ++i) {
            const std::string name = tag + "-chromium" + std::to_string(i);
            std::string err;
            // setsid: its own process group, so its renderers go with it
            Child c = teleop::tools::spawn(name, {"/usr/bin/setsid", kChromium, "--headless=new", "--no-sandbox", "--disable-gpu",
                                                  "--no-first-run", "--window-size=1280,800", "--user-data-dir=" + s.dir + "/" + name,
                                                  "http://127.0.0.1:" + std::to_string(port) + "/"},
                                           s.dir + "/" + name + ".log", &err);
            if (c.pid < 0) return "cannot start chromium: " + err;
            browsers.push_back(c);
            profiles.push_back(s.dir + "/" + name);
        }
        // ready when the station counts the five pages' WebSockets
        const bool up = teleop::test::wait_until([&] {
            const nlohmann::json j = json_of(http(port, "GET", "/api/state"));
            return j.is_object() && j.contains("station") && j["station"].value("clients", 0) >= kClients;
        }, 90);
        return up ? "" : "the five Chromium pages did not connect in 90 s";
    }
    void close() {
        stop = true;
        if (reader.joinable()) reader.join();
        ws.clear();
        for (Child& b : browsers) {
            kill(-b.pid, SIGTERM);
            if (!teleop::tools::wait_for(b, 10)) kill(-b.pid, SIGKILL), teleop::tools::wait_for(b, 5);
        }
        browsers.clear();
        std::error_code ignored;
        for (const std::string& p : profiles) std::filesystem::remove_all(p, ignored);
        profiles.clear();
    }
};

// One teleop-station (its defaults, or --nice 0) and its five clients.
struct StationRun {
    Child proc;
    int port = -1;
    Clients clients;

    // `extra`: more of the station's options (the layout's --cpu)
    std::string start(const Scratch& s, const std::string& name, bool nice0, const std::string& seg_m, const std::string& seg_s, bool chromium,
                      const std::vector<std::string>& extra) {
        std::vector<std::string> args{sys_test::bin("teleop-station"), "--listen", "127.0.0.1:0", "--master", seg_m, "--slave", seg_s};
        args.insert(args.end(), extra.begin(), extra.end());
        if (nice0) args.insert(args.end(), {"--nice", "0"});
        std::string err;
        proc = teleop::tools::spawn(name, args, s.dir + "/" + name + ".log", &err);
        if (proc.pid < 0) return "station: " + err;
        const std::string marker = "listening on http://127.0.0.1:";
        teleop::test::wait_until([&] { return s.read(name + ".log").find(marker) != std::string::npos; }, 30);
        const std::string text = s.read(name + ".log");
        if (text.find(marker) == std::string::npos) return "station did not start\n" + text;
        port = std::atoi(text.c_str() + text.find(marker) + marker.size());
        return clients.open(s, port, chromium, name);
    }
    // Stops (SIGSTOP) or resumes the station and its browsers.
    void pause(bool stopped) {
        const int sig = stopped ? SIGSTOP : SIGCONT;
        if (proc.pid > 0) kill(proc.pid, sig);
        for (const Child& b : clients.browsers) kill(-b.pid, sig);
    }
    bool serving() const { return http(port, "GET", "/api/stats").status == 200; }
    void stop() {
        if (proc.pid <= 0) return;
        pause(false);
        clients.close();
        teleop::tools::signal(proc, SIGINT);
        if (!teleop::tools::wait_for(proc, 10)) teleop::tools::signal(proc, SIGKILL), teleop::tools::wait_for(proc, 5);
        proc.pid = -1;
    }
};

}  // namespace bench_station
