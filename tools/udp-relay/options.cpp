#include "tools/udp-relay/options.hpp"

#include <cstdlib>
#include <cstring>

namespace relay {
namespace {

using teleop::rt::Nanos;

bool number(const char* s, double lo, double hi, double* out) {
    char* end = nullptr;
    const double v = std::strtod(s, &end);
    if (end == s || *end != 0 || !(v >= lo && v <= hi)) return false;
    *out = v;
    return true;
}

bool address(const std::string& s, teleop::link::PeerAddr* out, std::string* error) {
    const auto colon = s.rfind(':');
    double port = 0;
    if (colon == std::string::npos || !number(s.c_str() + colon + 1, 1, 65535, &port)) {
        *error = "'" + s + "' must be ADDRESS:PORT, e.g. 127.0.0.1:47801";
        return false;
    }
    if (!teleop::link::parse_ipv4(s.substr(0, colon), static_cast<std::uint16_t>(port), out, error)) return false;
    if ((out->ip >> 24) != 127) {
        *error = "'" + s + "' is not a loopback address: the relay is for tests on one host only";
        return false;
    }
    return true;
}

Nanos ms(double v) { return static_cast<Nanos>(v * 1e6); }

}  // namespace

const char* usage() {
    return "usage: udp-relay --listen-master PORT --listen-slave PORT --master 127.0.0.1:PORT --slave 127.0.0.1:PORT\n"
           "         [--seed N] [--duration S (default 60, max 3600)] [--direction both|m2s|s2m]\n"
           "         [--delay MS] [--jitter MS] [--drop P] [--burst START_P,END_P] [--reorder P]\n"
           "         [--reorder-delay MS] [--dup P] [--corrupt P] [--cut START_S,LEN_S]\n"
           "         [--forge-addr-every N] [--forge-key FILE --forge-every N] [--replay-every N]\n"
           "  P are probabilities per datagram in [0, 1]; MS up to 1000.\n";
}

bool parse(int argc, char** argv, Options* o, std::string* error) {
    bool have_master = false, have_slave = false;
    for (int i = 1; i < argc; ++i) {
        const std::string opt = argv[i];
        if (i + 1 >= argc) {
            *error = "option " + opt + " needs a value";
            return false;
        }
        const char* v = argv[++i];
        double d = 0, e = 0;
        const auto prob = [&](double* out) {
            if (number(v, 0, 1, out)) return true;
            *error = opt + " " + v + ": must be a probability in [0, 1]";
            return false;
        };
        const auto pair = [&](double lo, double hi, double* a, double* b) {
            const char* comma = std::strchr(v, ',');
            const std::string first = comma ? std::string(v, comma) : "";
            if (comma && number(first.c_str(), lo, hi, a) && number(comma + 1, lo, hi, b)) return true;
            *error = opt + " " + v + ": must be two numbers A,B";
            return false;
        };
        if (opt == "--listen-master" || opt == "--listen-slave") {
            if (!number(v, 1, 65535, &d)) { *error = opt + " " + v + ": must be a port 1..65535"; return false; }
            (opt == "--listen-master" ? o->listen_master : o->listen_slave) = static_cast<std::uint16_t>(d);
        } else if (opt == "--master") {
            if (!address(v, &o->master, error)) return false;
            have_master = true;
        } else if (opt == "--slave") {
            if (!address(v, &o->slave, error)) return false;
            have_slave = true;
        } else if (opt == "--seed") {
            o->seed = std::strtoull(v, nullptr, 10);
        } else if (opt == "--duration") {
            if (!number(v, 0.001, 3600, &d)) { *error = "--duration: seconds in (0, 3600]"; return false; }
            o->duration = static_cast<Nanos>(d * 1e9);
        } else if (opt == "--direction") {
            const std::string s = v;
            if (s != "both" && s != "m2s" && s != "s2m") { *error = "--direction: both, m2s or s2m"; return false; }
            o->m2s = s != "s2m";
            o->s2m = s != "m2s";
        } else if (opt == "--delay" || opt == "--jitter" || opt == "--reorder-delay") {
            if (!number(v, 0, 1000, &d)) { *error = opt + " " + v + ": milliseconds 0..1000"; return false; }
            (opt == "--delay" ? o->faults.delay : opt == "--jitter" ? o->faults.jitter : o->faults.reorder_delay) = ms(d);
        } else if (opt == "--drop") {
            if (!prob(&o->faults.loss)) return false;
        } else if (opt == "--reorder") {
            if (!prob(&o->faults.reorder)) return false;
        } else if (opt == "--dup") {
            if (!prob(&o->faults.duplicate)) return false;
        } else if (opt == "--corrupt") {
            if (!prob(&o->faults.corrupt)) return false;
        } else if (opt == "--burst") {
            if (!pair(0, 1, &d, &e)) return false;
            o->faults.burst_start = d;
            o->faults.burst_end = e;
        } else if (opt == "--cut") {
            if (!pair(0, 3600, &d, &e)) return false;
            o->cut_start = static_cast<Nanos>(d * 1e9);
            o->cut_len = static_cast<Nanos>(e * 1e9);
        } else if (opt == "--forge-addr-every" || opt == "--forge-every" || opt == "--replay-every") {
            if (!number(v, 1, 1e9, &d)) { *error = opt + ": a count >= 1"; return false; }
            (opt == "--forge-addr-every" ? o->forge_addr_every : opt == "--forge-every" ? o->forge_every : o->replay_every) =
                static_cast<std::uint64_t>(d);
        } else if (opt == "--forge-key") {
            o->forge_key = v;
        } else {
            *error = "unknown option " + opt;
            return false;
        }
    }
    if (!o->listen_master || !o->listen_slave || !have_master || !have_slave) {
        *error = "--listen-master, --listen-slave, --master and --slave are required";
        return false;
    }
    if (o->forge_every > 0 && o->forge_key.empty()) {
        *error = "--forge-every needs --forge-key FILE (a key that is not the link's)";
        return false;
    }
    return true;
}

}  // namespace relay
