// teleop-station: the operator's and the experimenter's pages in a browser (docs/station.md).
// A separate, non-real-time process: it polls the boxes' telemetry segments (read-only) and
// writes commands only through their command channels, so teleopd's loops never wait for it.
#include <sched.h>
#include <sodium.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "rt/config/config.hpp"
#include "tools/experiment/session_record.hpp"
#include "tools/teleop-station/http_server.hpp"

using namespace teleop::station;

namespace {

constexpr const char* kVersion = "1";

void usage(FILE* to) {
    std::fprintf(to,
                 "usage: teleop-station [--listen ADDR:PORT] [--master SEGMENT] [--slave SEGMENT] [options]\n"
                 "\n"
                 "  --listen ADDR:PORT  where to serve (default 127.0.0.1:8080; port 0: the kernel picks one)\n"
                 "  --allow-remote      permit an address other than loopback (needs --token)\n"
                 "  --token T           required by /api and /ws (?token=T, Authorization: Bearer T)\n"
                 "  --allow-origin O    another site's page that may use the station (e.g. https://app.foxglove.dev)\n"
                 "  --master SEGMENT    the master box's telemetry name (default master; - for none)\n"
                 "  --slave SEGMENT     the slave box's telemetry name (default slave; - for none)\n"
                 "  --sessions DIR      where session directories are written (default ./sessions)\n"
                 "  --config FILE       a box config, hashed into each session's sidecar (repeatable); its [camera]\n"
                 "                      table gives the camera's stream when there is no --camera\n"
                 "  --git-rev REV       the revision the sidecar names (default: git rev-parse HEAD here)\n"
                 "  --camera URL        the slave-side MJPEG stream the operator page shows (default: no camera)\n"
                 "  --rate HZ           frames per second to each page, 30..120 (default 30)\n"
                 "  --nice N            run SCHED_BATCH at nice N, 0..19 (default 10): the loops' CPU first\n"
                 "  --cpu N             pin the station to CPU N (one the loops do not use; default: any)\n"
                 "  --answers FROM      Exp. 1's answers from the page (default) or the Falcon's grip buttons\n"
                 "  --answer-buttons F,S with --answers buttons: the grip buttons (1..4) for first, second (default 1,2)\n"
                 "  --www DIR           the page assets (default: beside the program)\n"
                 "  --help, --version\n"
                 "pages: http://ADDR:PORT/ (operator), /experimenter; exit 0 on SIGINT/SIGTERM, 1 on error, 64 usage\n");
}

bool is_loopback(const std::string& a) { return a.rfind("127.", 0) == 0 || a == "::1"; }

std::string hash_configs(const std::vector<std::string>& files, std::string* why) {
    if (files.empty()) return "";
    if (sodium_init() < 0) return *why = "libsodium did not initialise", "";
    crypto_hash_sha256_state st;
    crypto_hash_sha256_init(&st);
    for (const std::string& f : files) {
        std::ifstream in(f, std::ios::binary);
        if (!in) return *why = "--config " + f + ": cannot read it", "";
        std::ostringstream s;
        s << in.rdbuf();
        const std::string text = s.str();
        crypto_hash_sha256_update(&st, reinterpret_cast<const unsigned char*>(text.data()), text.size());
    }
    unsigned char h[crypto_hash_sha256_BYTES];
    crypto_hash_sha256_final(&st, h);
    char hex[2 * crypto_hash_sha256_BYTES + 1];
    sodium_bin2hex(hex, sizeof hex, h, sizeof h);
    return std::string("sha256:") + hex;
}

std::string git_revision() {
    char exe[PATH_MAX] = {};
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    std::string dir = n > 0 ? std::string(exe, static_cast<std::size_t>(n)) : ".";
    dir = dir.substr(0, dir.rfind('/'));
    FILE* p = popen(("git -C '" + dir + "' rev-parse HEAD 2>/dev/null").c_str(), "r");
    if (!p) return "unknown";
    char buf[64] = {};
    const bool got = std::fgets(buf, sizeof buf, p) != nullptr;
    pclose(p);
    std::string r = got ? buf : "unknown";
    while (!r.empty() && (r.back() == '\n' || r.back() == '\r')) r.pop_back();
    return r.empty() ? "unknown" : r;
}

[[noreturn]] void bad_usage(const std::string& why) {
    std::fprintf(stderr, "teleop-station: %s (see --help)\n", why.c_str());
    std::exit(64);
}

}  // namespace

int main(int argc, char** argv) {
    StationOptions so;
    ServerOptions sv;
    bool allow_remote = false;
    int nice_level = 10, pin_cpu = -1;
    std::string www, git_rev;
    std::vector<std::string> configs;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const auto value = [&]() -> std::string {
            if (i + 1 >= argc) bad_usage(a + " needs a value");
            return argv[++i];
        };
        if (a == "--help" || a == "-h") return usage(stdout), 0;
        if (a == "--version") {
            std::printf("teleop-station %s, trial record version %d\n", kVersion, teleop::experiment::kRecordVersion);
            return 0;
        }
        if (a == "--listen") {
            const std::string v = value();
            const std::size_t colon = v.rfind(':');
            char* end = nullptr;
            const long port = colon == std::string::npos ? -1 : std::strtol(v.c_str() + colon + 1, &end, 10);
            if (colon == std::string::npos || colon == 0 || port < 0 || port > 65535 || *end != '\0')
                bad_usage("--listen wants ADDR:PORT, e.g. 127.0.0.1:8080");
            sv.address = v.substr(0, colon);
            if (sv.address.size() > 2 && sv.address.front() == '[' && sv.address.back() == ']') sv.address = sv.address.substr(1, sv.address.size() - 2);
            sv.port = static_cast<std::uint16_t>(port);
        } else if (a == "--allow-remote") {
            allow_remote = true;
        } else if (a == "--allow-origin") {
            const std::string v = value();
            if (v.rfind("http://", 0) != 0 && v.rfind("https://", 0) != 0) bad_usage("--allow-origin wants an origin, e.g. https://app.foxglove.dev");
            sv.allowed_origins.push_back(v);
        } else if (a == "--token") {
            sv.token = value();
            if (sv.token.size() < 8) bad_usage("--token wants at least 8 characters");
        } else if (a == "--master") {
            so.master = value();
        } else if (a == "--slave") {
            so.slave = value();
        } else if (a == "--sessions") {
            so.sessions_dir = value();
        } else if (a == "--config") {
            configs.push_back(value());
        } else if (a == "--git-rev") {
            git_rev = value();
        } else if (a == "--camera") {
            so.camera_url = value();
        } else if (a == "--answers") {
            const std::string v = value();
            if (v != "page" && v != "buttons") bad_usage("--answers wants page or buttons");
            so.answers_from_buttons = v == "buttons";
        } else if (a == "--answer-buttons") {
            const std::string v = value();
            if (v.size() != 3 || v[1] != ',' || v[0] < '1' || v[0] > '4' || v[2] < '1' || v[2] > '4' || v[0] == v[2])
                bad_usage("--answer-buttons wants FIRST,SECOND: two different grip buttons 1..4, e.g. 1,2");
            so.first_button = v[0] - '0', so.second_button = v[2] - '0';
        } else if (a == "--www") {
            www = value();
        } else if (a == "--nice") {
            nice_level = std::atoi(value().c_str());
            if (nice_level < 0 || nice_level > 19) bad_usage("--nice wants 0..19");
        } else if (a == "--cpu") {
            pin_cpu = std::atoi(value().c_str());
            if (pin_cpu < 0 || pin_cpu >= CPU_SETSIZE) bad_usage("--cpu wants a CPU number");
        } else if (a == "--rate") {
            so.rate_hz = std::atof(value().c_str());
            if (!(so.rate_hz >= 30 && so.rate_hz <= 120)) bad_usage("--rate wants 30..120 frames per second");
        } else {
            bad_usage("unknown option '" + a + "'");
        }
    }
    if (so.master == "-") so.master.clear();
    if (so.slave == "-") so.slave.clear();
    if (!is_loopback(sv.address) && !allow_remote)
        bad_usage("--listen " + sv.address + " is not loopback: the rig's commands would be open to the network; add --allow-remote and --token");
    if (!is_loopback(sv.address) && sv.token.empty()) bad_usage("--allow-remote needs --token");

    // Out of the loops' way (they run SCHED_FIFO on the rig; SCHED_OTHER where that is refused).
    const sched_param batch{};
    if (sched_setscheduler(0, SCHED_BATCH, &batch) != 0) std::fprintf(stderr, "teleop-station: warning: SCHED_BATCH: %s\n", std::strerror(errno));
    if (setpriority(PRIO_PROCESS, 0, nice_level) != 0) std::fprintf(stderr, "teleop-station: warning: nice %d: %s\n", nice_level, std::strerror(errno));
    if (pin_cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(static_cast<std::size_t>(pin_cpu), &set);
        if (sched_setaffinity(0, sizeof set, &set) != 0) return std::fprintf(stderr, "teleop-station: --cpu %d: %s\n", pin_cpu, std::strerror(errno)), 1;
    }

    std::string why;
    so.context.config_hash = hash_configs(configs, &why);
    if (!why.empty()) return std::fprintf(stderr, "teleop-station: %s\n", why.c_str()), 1;
    if (so.camera_url.empty() && !configs.empty()) {
        // the stream's address from the box configs' [camera] table (docs/config.md)
        std::vector<teleop::config::TeleopConfig> boxes(configs.size());
        for (std::size_t i = 0; i < configs.size(); ++i)
            if (!teleop::config::load_config(configs[i], &boxes[i], &why)) return std::fprintf(stderr, "teleop-station: %s\n", why.c_str()), 1;
        if (!teleop::config::camera_stream_url(boxes, &so.camera_url, &why)) return std::fprintf(stderr, "teleop-station: %s\n", why.c_str()), 1;
        if (!so.camera_url.empty()) std::printf("teleop-station: camera %s (camera.* of the config)\n", so.camera_url.c_str());
    }
    so.context.git_revision = git_rev.empty() ? git_revision() : git_rev;
    so.context.boxes = {{"master", so.master}, {"slave", so.slave}};
    Assets assets;
    if (www.empty()) www = default_www_dir();
    if (www.empty()) return std::fprintf(stderr, "teleop-station: no page assets found beside the program: give --www DIR\n"), 1;
    if (!assets.load(www, &why)) return std::fprintf(stderr, "teleop-station: %s\n", why.c_str()), 1;
    so.www = www;
    Station station(so, std::move(assets));
    return serve(station, sv);
}
