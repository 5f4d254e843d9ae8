#include "rt/teleopd/can_log_session.hpp"

#include <algorithm>
#include <cstdio>
#include <dirent.h>
#include <unistd.h>
#include <vector>

namespace teleop::teleopd {
namespace {

struct Series {
    std::string dir, stem, ext;  // "DIR/can.log" -> "DIR", "can", ".log"
};

Series split(const std::string& configured) {
    const std::size_t slash = configured.rfind('/');
    Series s;
    s.dir = slash == std::string::npos ? "." : configured.substr(0, slash == 0 ? 1 : slash);
    const std::string name = slash == std::string::npos ? configured : configured.substr(slash + 1);
    const std::size_t dot = name.rfind('.');
    s.stem = dot == std::string::npos || dot == 0 ? name : name.substr(0, dot);
    s.ext = dot == std::string::npos || dot == 0 ? "" : name.substr(dot);
    return s;
}

// "STEM-YYYYMMDDTHHMMSSZ-PID.EXT": the series' own files only, never anything else in DIR.
bool in_series(const Series& s, const std::string& name) {
    const std::string head = s.stem + "-";
    if (name.rfind(head, 0) != 0 || name.size() < head.size() + 16 + 2 + s.ext.size()) return false;
    if (name.compare(name.size() - s.ext.size(), s.ext.size(), s.ext) != 0) return false;
    const std::string stamp = name.substr(head.size(), 16);
    for (std::size_t i = 0; i < stamp.size(); ++i) {
        const bool digit = stamp[i] >= '0' && stamp[i] <= '9';
        if (i == 8 ? stamp[i] != 'T' : i == 15 ? stamp[i] != 'Z' : !digit) return false;
    }
    return name[head.size() + 16] == '-';
}

}  // namespace

std::string session_log_path(const std::string& configured, std::time_t start, pid_t pid) {
    const Series s = split(configured);
    std::tm utc{};
    gmtime_r(&start, &utc);
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &utc);
    return s.dir + "/" + s.stem + "-" + stamp + "-" + std::to_string(pid) + s.ext;
}

int prune_session_logs(const std::string& configured, unsigned keep, std::string* note) {
    const Series s = split(configured);
    note->clear();
    DIR* d = ::opendir(s.dir.c_str());
    if (d == nullptr) return 0;
    std::vector<std::string> logs;
    while (const dirent* e = ::readdir(d))
        if (in_series(s, e->d_name)) logs.push_back(e->d_name);
    ::closedir(d);
    std::sort(logs.begin(), logs.end());  // the UTC stamp sorts them by start
    int removed = 0;
    const std::size_t room = keep > 0 ? keep - 1 : 0;
    for (std::size_t i = 0; logs.size() > room && i < logs.size() - room; ++i) {
        const std::string p = s.dir + "/" + logs[i];
        if (::unlink(p.c_str()) == 0) {
            ++removed;
            *note += (note->empty() ? "" : ", ") + logs[i];
        }
        ::unlink((p + ".1").c_str());
    }
    return removed;
}

}  // namespace teleop::teleopd
