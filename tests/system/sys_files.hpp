// Files for the process-level suites: a scratch directory with a key and configs, and the
// binaries built beside the suite (build/<variant>/tests/X -> build/bin/Y, the default build).
#pragma once

#include <climits>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

#include "ipc/link/auth.hpp"
#include "tests/support/objects_file.hpp"

namespace sys_test {

inline std::string repo_root() {
    char exe[PATH_MAX] = {};
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    std::string p(exe, n > 0 ? static_cast<std::size_t>(n) : 0);
    // build/tests/X or build/<variant>/tests/X
    p = p.substr(0, p.rfind("/build/"));
    return p;
}

inline std::string bin(const std::string& name) { return repo_root() + "/build/bin/" + name; }

struct Scratch {
    std::string dir;
    Scratch() {
        char d[] = "/tmp/teleop-proc-XXXXXX";
        dir = mkdtemp(d) ? d : "/tmp";
        std::string err;
        teleop::link::write_key_file(dir + "/link.key", &err);
    }
    std::string write(const std::string& name, const std::string& text) const {
        const std::string p = dir + "/" + name;
        std::ofstream(p) << text;
        return p;
    }
    std::string read(const std::string& name) const {
        std::ifstream in(dir + "/" + name);
        std::ostringstream text;
        if (in) text << in.rdbuf();
        return text.str();
    }
};

// A box's config for a run of `trials` objects over UDP between two addresses (a slave's
// emulated world reads the source tree's objects file).
inline std::string box_config(const char* role, const std::string& self, int self_port, const std::string& peer,
                              int peer_port, const std::string& segment, const std::string& emulation) {
    std::string t = std::string("role = \"") + role + "\"\n[devices]\n" + (role[0] == 'm' ? "falcon" : "hand") +
                    " = \"emulated\"\n[link]\npeer = \"" + peer + "\"\npeer_port = " + std::to_string(peer_port) +
                    "\nbind = \"" + self + "\"\nbind_port = " + std::to_string(self_port) +
                    "\nkey_file = \"link.key\"\nlost_after = 250\n[rt]\npolicy = \"best_effort\"\n"
                    "io = { priority = 60, cpu = -1 }\nlink = { priority = 55, cpu = -1 }\n"
                    "estimator = { priority = 50, cpu = -1 }\n[telemetry]\nname = \"" + segment + "\"\n";
    const std::string objects = role[0] == 's' ? "objects_file = \"" + teleop::test::objects_file() + "\"\n" : "";
    return t + "[emulation]\n" + objects + emulation + "\n";
}

}  // namespace sys_test
