#include "rt/teleopd/can_log_session.hpp"

#include <algorithm>
#include <cstdio>
#include <dirent.h>
#include <unistd.h>
#include <utility>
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

bool is_stamp(const std::string& name, std::size_t at) {  // YYYYMMDDTHHMMSSZ then '-'
    if (name.size() < at + 17) return false;
    for (std::size_t i = 0; i < 16; ++i) {
        const char c = name[at + i];
        const bool digit = c >= '0' && c <= '9';
        if (i == 8 ? c != 'T' : i == 15 ? c != 'Z' : !digit) return false;
    }
    return name[at + 16] == '-';
}

// A log of the series: "STEM-NNNNNN-YYYYMMDDTHHMMSSZ-PID.EXT" (*number = N), or an older
// teleopd's "STEM-YYYYMMDDTHHMMSSZ-PID.EXT" (*number = 0); never anything else in DIR.
bool in_series(const Series& s, const std::string& name, unsigned long* number) {
    const std::string head = s.stem + "-";
    if (name.rfind(head, 0) != 0 || name.size() < head.size() + s.ext.size()) return false;
    if (name.compare(name.size() - s.ext.size(), s.ext.size(), s.ext) != 0) return false;
    if (is_stamp(name, head.size())) {
        *number = 0;
        return true;
    }
    std::size_t at = head.size(), digits = 0;
    unsigned long n = 0;
    while (at < name.size() && name[at] >= '0' && name[at] <= '9' && digits < 12) {
        n = n * 10 + static_cast<unsigned long>(name[at++] - '0');
        ++digits;
    }
    if (digits < 6 || at >= name.size() || name[at] != '-' || !is_stamp(name, at + 1)) return false;
    *number = n;
    return true;
}

// The series' logs, oldest first: by number, then (the unnumbered older ones) by name.
std::vector<std::pair<unsigned long, std::string>> series_logs(const Series& s) {
    std::vector<std::pair<unsigned long, std::string>> logs;
    DIR* d = ::opendir(s.dir.c_str());
    if (d == nullptr) return logs;
    while (const dirent* e = ::readdir(d)) {
        unsigned long n = 0;
        if (in_series(s, e->d_name, &n)) logs.emplace_back(n, e->d_name);
    }
    ::closedir(d);
    std::sort(logs.begin(), logs.end());
    return logs;
}

}  // namespace

unsigned long next_session_number(const std::string& configured) {
    const auto logs = series_logs(split(configured));
    return logs.empty() ? 1 : logs.back().first + 1;
}

std::string session_log_path(const std::string& configured, unsigned long number, std::time_t start, pid_t pid) {
    const Series s = split(configured);
    std::tm utc{};
    gmtime_r(&start, &utc);
    char stamp[32], num[24];
    std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &utc);
    std::snprintf(num, sizeof num, "%06lu", number);
    return s.dir + "/" + s.stem + "-" + num + "-" + stamp + "-" + std::to_string(pid) + s.ext;
}

int prune_session_logs(const std::string& configured, unsigned keep, std::string* note) {
    const Series s = split(configured);
    note->clear();
    const auto logs = series_logs(s);
    int removed = 0;
    const std::size_t room = keep > 0 ? keep - 1 : 0;
    for (std::size_t i = 0; logs.size() > room && i < logs.size() - room; ++i) {
        const std::string p = s.dir + "/" + logs[i].second;
        if (::unlink(p.c_str()) == 0) {
            ++removed;
            *note += (note->empty() ? "" : ", ") + logs[i].second;
        }
        ::unlink((p + ".1").c_str());
    }
    return removed;
}

}  // namespace teleop::teleopd
