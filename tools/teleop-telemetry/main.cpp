// teleop-telemetry: lists telemetry segments, shows one live, dumps channels as CSV, reports
// lost samples. A pure reader: it maps segments read-only and cannot disturb their writers.
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "tools/teleop-telemetry/commands.hpp"
#include "rt/version.hpp"

namespace {

void usage(FILE* to) {
    std::fprintf(to,
                 "usage: teleop-telemetry --list\n"
                 "       teleop-telemetry --watch NAME [--interval MS] [--duration S]\n"
                 "       teleop-telemetry --csv NAME [--channel C] [--duration S | --samples N] [--from-oldest]\n"
                 "       teleop-telemetry --remove-stale\n"
                 "       teleop-telemetry --demo NAME [--duration S]\n"
                 "\n"
                 "  --list          every /dev/shm/teleop-* segment: size, channels, writer pid and state\n"
                 "  --watch NAME    live view of segment NAME (refreshes every --interval ms, default 500)\n"
                 "  --csv NAME      samples as CSV on stdout; one channel: wide rows, several: long rows\n"
                 "                  (channel,sample,field,unit,value); lost samples reported on stderr\n"
                 "  --channel C     only channel C (--csv)\n"
                 "  --samples N     stop after N samples per channel (--csv)\n"
                 "  --duration S    stop after S seconds (default: until Ctrl-C)\n"
                 "  --from-oldest   start with what the rings still hold, not with the next new sample\n"
                 "  --remove-stale  delete segments whose writer crashed (pid not running)\n"
                 "  --demo NAME     write a 1 kHz demo segment NAME (sine, counter) to try the viewer\n");
}

bool parse_double(const char* s, double& out) {
    char* end = nullptr;
    errno = 0;
    out = std::strtod(s, &end);
    return errno == 0 && end != s && *end == '\0' && out > 0;
}

bool parse_u64(const char* s, std::uint64_t& out) {
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(s, &end, 10);
    out = v;
    return errno == 0 && end != s && *end == '\0' && v > 0 && s[0] != '-';
}

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

}  // namespace

namespace teleop::tools {
bool stop_requested() { return g_stop != 0; }
}  // namespace teleop::tools

int main(int argc, char** argv) {
    if (teleop::answered_version(argc, argv, "teleop-telemetry")) return 0;
    using namespace teleop::tools;
    enum class Mode { none, list, watch, csv, remove_stale, demo } mode = Mode::none;
    Options o;
    int modes = 0;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        const char* val = i + 1 < argc ? argv[i + 1] : nullptr;
        const auto need = [&](const char* what) {
            if (val == nullptr) {
                std::fprintf(stderr, "teleop-telemetry: %s needs %s\n", arg.c_str(), what);
                std::exit(2);
            }
            ++i;
            return std::string(val);
        };
        const auto bad = [&](const char* what) {
            std::fprintf(stderr, "teleop-telemetry: %s: '%s' is not %s\n", arg.c_str(), val, what);
            std::exit(2);
        };
        if (arg == "--list") {
            mode = Mode::list, ++modes;
        } else if (arg == "--remove-stale") {
            mode = Mode::remove_stale, ++modes;
        } else if (arg == "--watch") {
            mode = Mode::watch, ++modes, o.segment = need("a segment name");
        } else if (arg == "--csv") {
            mode = Mode::csv, ++modes, o.segment = need("a segment name");
        } else if (arg == "--demo") {
            mode = Mode::demo, ++modes, o.segment = need("a segment name");
        } else if (arg == "--channel") {
            o.channel = need("a channel name");
        } else if (arg == "--duration") {
            need("seconds");
            if (!parse_double(val, o.duration_s)) bad("a positive number of seconds");
        } else if (arg == "--samples") {
            need("a count");
            if (!parse_u64(val, o.samples)) bad("a positive count");
        } else if (arg == "--interval") {
            need("milliseconds");
            if (!parse_double(val, o.interval_ms)) bad("a positive number of milliseconds");
        } else if (arg == "--from-oldest") {
            o.from_oldest = true;
        } else if (arg == "--help" || arg == "-h") {
            usage(stdout);
            return 0;
        } else {
            std::fprintf(stderr, "teleop-telemetry: unknown option '%s'\n", arg.c_str());
            usage(stderr);
            return 2;
        }
    }
    if (modes != 1) {
        std::fprintf(stderr, "teleop-telemetry: give exactly one of --list, --watch, --csv, --remove-stale, --demo\n");
        usage(stderr);
        return 2;
    }
    if (o.duration_s > 0 && o.samples > 0) {
        std::fprintf(stderr, "teleop-telemetry: give --duration or --samples, not both\n");
        return 2;
    }
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    signal(SIGPIPE, SIG_IGN);  // `| head` ends the CSV cleanly through a write error instead
    switch (mode) {
        case Mode::list: return cmd_list();
        case Mode::remove_stale: return cmd_remove_stale();
        case Mode::watch: return cmd_watch(o);
        case Mode::csv: return cmd_csv(o);
        case Mode::demo: return cmd_demo(o);
        case Mode::none: break;
    }
    return 2;
}
