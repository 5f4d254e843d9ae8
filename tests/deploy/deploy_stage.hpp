// The staged install for the deployment suites: `make install DESTDIR=STAGE PREFIX=/usr/local` of
// this tree once per suite, the units' settings read back from the installed files, and commands
// run as the unit would run them (its user, capabilities, limits, CPUs), optionally inside a
// network namespace.
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include "tests/system/sys_files.hpp"

namespace deploy_test {

inline std::string slurp(const std::string& path) {
    std::ifstream in(path);
    std::ostringstream t;
    if (in) t << in.rdbuf();
    return t.str();
}

// Runs `cmd` under sh with stdout and stderr in *out; its exit code (-1 if it did not exit).
inline int sh(const std::string& cmd, std::string* out = nullptr) {
    std::FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
    if (p == nullptr) return -1;
    std::string text;
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) text.append(buf, n);
    const int st = ::pclose(p);
    if (out) *out = text;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

// The [Service] settings of an installed unit, last assignment wins (as systemd reads them).
inline std::map<std::string, std::string> unit_settings(const std::string& path) {
    std::map<std::string, std::string> m;
    std::istringstream in(slurp(path));
    std::string l;
    while (std::getline(in, l)) {
        if (l.empty() || l[0] == '#' || l[0] == '[') continue;
        const std::size_t eq = l.find('=');
        if (eq != std::string::npos) m[l.substr(0, eq)] = l.substr(eq + 1);
    }
    return m;
}

struct Stage {
    std::string root;    // DESTDIR
    std::string prefix = "/usr/local";
    std::string bin(const std::string& name) const { return root + prefix + "/bin/" + name; }
    std::string etc(const std::string& name) const { return root + "/etc/teleop/" + name; }
    std::string unit(const std::string& name) const { return root + "/etc/systemd/system/" + name; }
};

// Stages the install; "" or what went wrong. The stage's directories are traversable by the unit
// user, as /usr/local and /etc are.
inline std::string stage_install(Stage* s) {
    char d[] = "/tmp/teleop-stage-XXXXXX";
    if (mkdtemp(d) == nullptr) return std::string("mkdtemp: ") + std::strerror(errno);
    s->root = d;
    ::chmod(d, 0755);
    std::string out;
    // a make inside make test: none of the outer make's job server or flags
    const std::string cmd = "cd " + sys_test::repo_root() + " && env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -s install DESTDIR=" +
                            s->root + " PREFIX=" + s->prefix;
    if (sh(cmd, &out) != 0) return cmd + " failed:\n" + out;
    return "";
}

// The teleop user as the shipped sysusers.d file declares it (CI runs as root; created if absent).
inline std::string ensure_unit_user() {
    std::string out;
    if (sh("getent passwd teleop >/dev/null") == 0) return "";
    const std::string f = sys_test::repo_root() + "/tools/deploy/teleop.sysusers";
    if (sh("systemd-sysusers " + f, &out) != 0 || sh("getent passwd teleop >/dev/null") != 0)
        return "systemd-sysusers " + f + " did not create user teleop:\n" + out;
    return "";
}

// argv that runs `cmd` as the unit `unit_path` would: its User/Group, AmbientCapabilities (also
// the only bounding set, NoNewPrivileges), CPUAffinity; `netns` non-empty: inside that namespace.
// The unit's LimitRTPRIO/LimitMEMLOCK are applied to this process first (apply_unit_limits) so
// every child inherits them.
inline std::vector<std::string> as_unit(const std::string& unit_path, const std::string& netns,
                                        const std::vector<std::string>& cmd) {
    auto u = unit_settings(unit_path);
    std::string caps;  // "CAP_SYS_NICE CAP_IPC_LOCK" -> "+sys_nice,+ipc_lock"
    std::istringstream in(u["AmbientCapabilities"]);
    for (std::string c; in >> c;) {
        std::string n = c.substr(4);
        for (char& ch : n) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
        caps += (caps.empty() ? "+" : ",+") + n;
    }
    std::string cpus = u["CPUAffinity"];
    for (char& ch : cpus) ch = ch == ' ' ? ',' : ch;
    std::vector<std::string> a;
    if (!netns.empty()) a = {"/usr/sbin/ip", "netns", "exec", netns};
    if (!cpus.empty()) a.insert(a.end(), {"/usr/bin/taskset", "-c", cpus});
    a.insert(a.end(), {"/usr/bin/setpriv", "--reuid=" + u["User"], "--regid=" + u["Group"], "--init-groups",
                       "--inh-caps=" + caps, "--ambient-caps=" + caps, "--bounding-set=-all," + caps});
    if (u["NoNewPrivileges"] == "yes") a.push_back("--no-new-privs");
    a.push_back("--");
    a.insert(a.end(), cmd.begin(), cmd.end());
    return a;
}

// Sets this process's RLIMIT_RTPRIO/RLIMIT_MEMLOCK to the unit's. Raising a hard limit needs
// CAP_SYS_RESOURCE, which a container may lack: then the returned note says which limit could
// not be applied (the unit's capabilities still grant SCHED_FIFO and mlockall).
inline std::string apply_unit_limits(const std::string& unit_path) {
    auto u = unit_settings(unit_path);
    std::string note;
    const auto set = [&](int res, const char* name, const std::string& v) {
        if (v.empty()) return;
        const rlim_t want = v == "infinity" ? RLIM_INFINITY : static_cast<rlim_t>(std::stoull(v));
        const rlimit r{want, want};
        if (setrlimit(res, &r) != 0) note += std::string(name) + "=" + v + " not applied here (" + std::strerror(errno) + "); ";
    };
    set(RLIMIT_RTPRIO, "LimitRTPRIO", u["LimitRTPRIO"]);
    set(RLIMIT_MEMLOCK, "LimitMEMLOCK", u["LimitMEMLOCK"]);
    return note;
}

// `text` (a TOML file) with `section.key = value`: the key's line replaced, or added under the
// section's header (the section added at the end if missing).
inline std::string set_key(const std::string& text, const std::string& section, const std::string& key,
                           const std::string& value) {
    std::istringstream in(text);
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    std::string current;
    int header = -1;
    for (std::size_t i = 0; i < lines.size(); ++i) {
        const std::string& l = lines[i];
        if (!l.empty() && l[0] == '[') {
            current = l.substr(1, l.find(']') - 1);
            if (current == section) header = static_cast<int>(i);
            continue;
        }
        if (current == section && l.rfind(key + " ", 0) == 0) {
            lines[i] = key + " = " + value;
            header = -2;
            break;
        }
    }
    if (header == -1) {
        lines.push_back("[" + section + "]");
        lines.push_back(key + " = " + value);
    } else if (header >= 0) {
        lines.insert(lines.begin() + header + 1, key + " = " + value);
    }
    std::string out;
    for (const std::string& l : lines) out += l + "\n";
    return out;
}

}  // namespace deploy_test
