// The pre-flight's file lines: what the unit user (teleop) must read or write. Run as that user
// (as the unit runs it) each is opened; run as root, the modes are checked for user teleop.
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <grp.h>
#include <pwd.h>
#include <sodium.h>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include "drivers/falcon/boot_table.hpp"
#include "ipc/link/auth.hpp"
#include "rt/teleopd/preflight_report.hpp"

namespace teleop::teleopd {
namespace {


struct Who {
    uid_t uid;
    std::vector<gid_t> gids;
};

bool may(const struct stat& st, const Who& w, unsigned bits) {  // 4 read, 2 write, 1 search
    if (st.st_uid == w.uid) return (st.st_mode >> 6 & bits) == bits;
    for (gid_t g : w.gids)
        if (st.st_gid == g) return (st.st_mode >> 3 & bits) == bits;
    return (st.st_mode & bits) == bits;
}

// "" if `w` may search every directory above `path` and have `bits` on `path` itself.
std::string may_path(const std::string& path, const Who& w, unsigned bits) {
    struct stat st {};
    for (std::size_t i = path.find('/', 1); i != std::string::npos; i = path.find('/', i + 1)) {
        const std::string dir = path.substr(0, i);
        if (::stat(dir.c_str(), &st) == 0 && !may(st, w, 1)) return "user teleop cannot enter " + dir;
    }
    if (::stat(path.c_str(), &st) != 0) return std::string(std::strerror(errno));
    if (!may(st, w, bits)) {
        const group* g = getgrgid(st.st_gid);
        char mode[8];
        std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
        return std::string("user teleop may not ") + (bits & 2 ? "write" : "read") + " it (group " +
               (g ? g->gr_name : std::to_string(st.st_gid)) + ", mode " + mode + "): chgrp teleop " + path;
    }
    return "";
}

// The unit user as root sees it; nullopt-like: uid 0 when there is no such user.
bool unit_user(Who* w, std::string* why) {
    const char* kUnitUser = "teleop";  // User= of tools/deploy/teleopd-*.service
    const passwd* pw = getpwnam(kUnitUser);
    if (pw == nullptr) {
        *why = "no user teleop (make install creates it with systemd-sysusers)";
        return false;
    }
    int n = 32;
    w->uid = pw->pw_uid;
    w->gids.assign(static_cast<std::size_t>(n), 0);
    if (getgrouplist(kUnitUser, pw->pw_gid, w->gids.data(), &n) < 0) w->gids.assign(1, pw->pw_gid);
    else w->gids.resize(static_cast<std::size_t>(n));
    return true;
}

std::string unit_user_writes_dir(const PreflightReport& r, const std::string& dir) {
    if (!r.as_unit() || ::geteuid() != 0) return ::access(dir.c_str(), W_OK | X_OK) == 0 ? "" : std::strerror(errno);
    Who w{};
    std::string why;
    if (!unit_user(&w, &why)) return why;
    return may_path(dir, w, 3);
}

// Paths the hardened units cannot see: ProtectHome=yes, PrivateTmp=yes.
bool hidden_from_unit(const std::string& p) {
    for (const char* d : {"/home/", "/root/", "/run/user/", "/tmp/", "/var/tmp/"})
        if (p.rfind(d, 0) == 0) return true;
    return false;
}

void check_firmware(PreflightReport& r) {
    const std::string& path = r.cfg().falcon_firmware;
    if (path.empty()) {
        r.warn("falcon firmware", "not set: only a Falcon whose firmware still runs will start; a power-cycled Falcon "
                                  "needs nvent_firmware.bin (docs/deploy.md step 4)", "devices.falcon_firmware");
        return;
    }
    if (hidden_from_unit(path)) {
        r.line(false, "falcon firmware", path + " is hidden from the unit (ProtectHome/PrivateTmp): put it in /etc/teleop/",
               "devices.falcon_firmware");
        return;
    }
    if (const std::string e = unit_user_may(r, path); !e.empty()) {
        r.line(false, "falcon firmware", path + ": " + e, "devices.falcon_firmware");
        return;
    }
    std::vector<std::uint8_t> image;
    falcon::BootTableInfo info;
    if (const std::string e = falcon::load_boot_table(path, image, info); !e.empty()) {
        r.line(false, "falcon firmware", e, "devices.falcon_firmware");
        return;
    }
    std::uint8_t sha[crypto_hash_sha256_BYTES];
    crypto_hash_sha256(sha, image.data(), image.size());
    char hex[2 * sizeof sha + 1];
    sodium_bin2hex(hex, sizeof hex, sha, sizeof sha);
    char entry[16];
    std::snprintf(entry, sizeof entry, "0x%06X", static_cast<unsigned>(info.entry_point));
    r.line(true, "falcon firmware",
           path + ": TI boot table, " + std::to_string(image.size()) + " bytes, " + std::to_string(info.blocks) +
               " blocks, entry " + entry + ", SHA-256 " + hex,
           "devices.falcon_firmware");
}

void check_can_log(PreflightReport& r) {
    const std::string& path = r.cfg().can_log_file;
    if (r.cfg().role != config::Role::kSlave || path.empty()) return;
    const std::string dir = path.substr(0, path.rfind('/') == 0 ? 1 : path.rfind('/'));
    struct stat st {};
    if (::stat(dir.c_str(), &st) != 0 && dir == "/var/log/teleop") {
        r.line(true, "can.log_file", dir + " is made by the unit (LogsDirectory=teleop) at its first start", "can.log_file");
        return;
    }
    const std::string e = unit_user_writes_dir(r, dir);
    r.line(e.empty(), "can.log_file", e.empty() ? "writable: " + dir : dir + ": " + e, "can.log_file");
}

}  // namespace

std::string unit_user_may(const PreflightReport& r, const std::string& path, unsigned bits) {
    if (!r.as_unit() || ::geteuid() != 0) {
        const int fd = ::open(path.c_str(), (bits & 2 ? O_RDWR : O_RDONLY) | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
        if (fd < 0) return std::strerror(errno);
        ::close(fd);
        return "";
    }
    Who w{};
    std::string why;
    if (!unit_user(&w, &why)) return why;
    return may_path(path, w, bits);
}

void check_files(PreflightReport& r) {
    const config::TeleopConfig& cfg = r.cfg();
    const std::string ce = unit_user_may(r, cfg.source);
    r.line(ce.empty(), "config readable", ce.empty() ? (r.as_unit() ? "by the unit user" : "by this user") : ce, nullptr);
    std::string err;
    link::Key key;
    bool ok = link::load_key_file(cfg.link.key_file, &key, &err);
    if (ok) err = unit_user_may(r, cfg.link.key_file), ok = err.empty();
    r.line(ok, "link.key_file", ok ? cfg.link.key_file + ", fingerprint " + link::key_fingerprint(key) : err, "link.key_file");
    if (cfg.role == config::Role::kMaster && !cfg.falcon.emulated) check_firmware(r);
    if (cfg.role == config::Role::kSlave && cfg.hand.emulated) {
        const std::string oe = unit_user_may(r, cfg.emulation.objects_file);
        r.line(oe.empty(), "emulation.objects_file", cfg.emulation.objects_file + (oe.empty() ? "" : ": " + oe),
               "emulation.objects_file");
    }
    check_can_log(r);
}

}  // namespace teleop::teleopd
