#include "tools/teleop-latency/options.hpp"

#include <algorithm>
#include <cstdlib>
#include <iterator>
#include <unistd.h>

namespace teleop::tools {
namespace {

bool to_long(const std::string& s, long& v) {
    if (s.empty()) return false;
    char* end = nullptr;
    v = std::strtol(s.c_str(), &end, 10);
    return *end == '\0';
}

bool parse_duration(const std::string& s, double& seconds) {
    if (s.empty()) return false;
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    const std::string unit(end);
    double scale = 1;
    if (unit == "m" || unit == "M") scale = 60;
    else if (unit == "h" || unit == "H") scale = 3600;
    else if (unit == "d" || unit == "D") scale = 86400;
    else if (!unit.empty() && unit != "s" && unit != "S") return false;
    seconds = v * scale;
    return v >= 0;
}

// "3-5,0" -> {3, 4, 5, 0}
bool parse_cpuset(const std::string& s, std::vector<int>& cpus) {
    std::size_t i = 0;
    while (i < s.size()) {
        const std::size_t comma = s.find(',', i);
        const std::string part = s.substr(i, comma == std::string::npos ? std::string::npos : comma - i);
        const std::size_t dash = part.find('-');
        long lo = 0, hi = 0;
        if (!to_long(part.substr(0, dash), lo)) return false;
        hi = lo;
        if (dash != std::string::npos && !to_long(part.substr(dash + 1), hi)) return false;
        if (lo < 0 || hi < lo || hi > 4095) return false;
        for (long c = lo; c <= hi; ++c) cpus.push_back(static_cast<int>(c));
        if (comma == std::string::npos) break;
        i = comma + 1;
    }
    return !cpus.empty();
}

bool is_number_start(const char* s) { return s && s[0] >= '0' && s[0] <= '9'; }

}  // namespace

const char* latency_usage() {
    return "usage: teleop-latency [options]\n"
           "  -p PRIO  --priority=PRIO   SCHED_FIFO priority of the measuring threads (default 80)\n"
           "  -i INTV  --interval=INTV   base interval in us (default 1000)\n"
           "  -d DIST  --distance=DIST   interval added per further thread in us (default 500)\n"
           "  -l LOOPS --loops=LOOPS     cycles per thread; 0 = until -D or Ctrl-C (default 0)\n"
           "  -D TIME  --duration=TIME   run time, suffix s/m/h/d\n"
           "  -t [NUM] --threads[=NUM]   NUM threads; bare -t: one per CPU (default 1)\n"
           "  -a [CPUSET] --affinity[=CPUSET]  pin thread N to CPU N, or round-robin over CPUSET\n"
           "  -m       --mlockall        lock current and future memory\n"
           "  -q       --quiet           print only the final result\n"
           "  -h US    --histogram=US    print a 1 us histogram up to US (no summary lines, as cyclictest)\n"
           "           --json=FILE       write the result as cyclictest's JSON\n"
           "           --enforce         refuse to run without PREEMPT_RT, SCHED_FIFO, memlock, PM QoS\n"
           "           --help            this text\n"
           "Output formats are cyclictest's (rt-tests 2.x); measurements use teleop's periodic runner.\n";
}

std::string parse_latency_options(int argc, char** argv, LatencyOptions& o) {
    for (int i = 0; i < argc; ++i) o.cmdline += (i ? " " : "") + std::string(argv[i]);
    std::vector<std::string> args(argv + 1, argv + argc);
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string arg = args[i];
        std::string name, value;
        bool has_value = false;
        if (arg.rfind("--", 0) == 0) {
            const auto eq = arg.find('=');
            name = arg.substr(2, eq == std::string::npos ? std::string::npos : eq - 2);
            if (eq != std::string::npos) { value = arg.substr(eq + 1); has_value = true; }
            static const char* const longs[][2] = {{"priority", "p"}, {"interval", "i"}, {"distance", "d"},
                                                   {"loops", "l"}, {"duration", "D"}, {"threads", "t"},
                                                   {"affinity", "a"}, {"mlockall", "m"}, {"quiet", "q"},
                                                   {"histogram", "h"}};
            for (const auto& l : longs) if (name == l[0]) name = l[1];
        } else if (arg.size() >= 2 && arg[0] == '-') {
            name = arg.substr(1, 1);
            if (arg.size() > 2 && (name == "m" || name == "q")) {
                args.insert(args.begin() + static_cast<long>(i) + 1, "-" + arg.substr(2));  // -mq
            } else if (arg.size() > 2) {
                value = arg.substr(2);
                has_value = true;
            }
        } else {
            return "unexpected argument '" + arg + "'";
        }
        static const char* const known[] = {"p", "i", "d", "l", "D", "t", "a", "m", "q", "h", "json", "enforce", "help"};
        if (std::find(std::begin(known), std::end(known), name) == std::end(known)) return "unknown option '" + arg + "'";
        const bool optional = name == "t" || name == "a";
        const bool flag = name == "m" || name == "q" || name == "enforce" || name == "help";
        if (!flag && !has_value && i + 1 < args.size() && (!optional || is_number_start(args[i + 1].c_str()))) {
            value = args[++i];
            has_value = true;
        }
        if (!flag && !optional && !has_value) return "option " + arg + " needs a value";
        long v = 0;
        const std::string bad = "bad value '" + value + "' for " + arg;
        if (name == "p") {
            if (!to_long(value, v) || v < 0 || v > 99) return bad + " (priority 0..99)";
            o.priority = static_cast<int>(v);
        } else if (name == "i") {
            if (!to_long(value, v) || v <= 0) return bad + " (interval in us, > 0)";
            o.interval_us = v;
        } else if (name == "d") {
            if (!to_long(value, v) || v < 0) return bad + " (distance in us, >= 0)";
            o.distance_us = v;
        } else if (name == "l") {
            if (!to_long(value, v) || v < 0) return bad + " (loop count, >= 0)";
            o.loops = static_cast<std::uint64_t>(v);
        } else if (name == "D") {
            if (!parse_duration(value, o.duration_s)) return bad + " (duration, e.g. 10, 10s, 5m, 1h)";
        } else if (name == "t") {
            if (!has_value) o.threads = static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN));
            else if (!to_long(value, v) || v < 1 || v > 1024) return bad + " (thread count, >= 1)";
            else o.threads = static_cast<int>(v);
        } else if (name == "a") {
            o.affinity = true;
            if (has_value && !parse_cpuset(value, o.cpus)) return bad + " (CPU set, e.g. 1 or 0-1,3)";
        } else if (name == "m") {
            o.mlockall = true;
        } else if (name == "q") {
            o.quiet = true;
        } else if (name == "h") {
            if (!to_long(value, v) || v <= 0 || v > 1'000'000) return bad + " (histogram size in us, 1..1000000)";
            o.histogram_us = v;
        } else if (name == "json") {
            if (value.empty()) return "option --json needs a file name";
            o.json_file = value;
        } else if (name == "enforce") {
            o.enforce = true;
        } else if (name == "help") {
            o.help = true;
        } else {
            return "unknown option '" + arg + "'";
        }
    }
    if (o.histogram_us > 0) o.distance_us = 0;  // as cyclictest: -h runs all threads alike
    return "";
}

}  // namespace teleop::tools
