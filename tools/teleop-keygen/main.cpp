// teleop-keygen [--group NAME] FILE: writes the link's pre-shared key, 32 random bytes from
// libsodium's CSPRNG, to a new file (never overwrites): mode 0600, or with --group root:NAME 0640,
// the deployed rule (link::kKeyRule). teleop-keygen --check FILE loads a key file with the checks
// teleopd applies and prints its fingerprint, which teleopd's start-up line also prints.
#include <cstdio>
#include <grp.h>
#include <pwd.h>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

#include "ipc/link/auth.hpp"

namespace {

constexpr const char* kVersion = "teleop-keygen (teleop firmware) 1.0";

int usage(FILE* to, int code) {
    std::fprintf(to,
                 "usage: teleop-keygen [--group NAME] FILE  write a new 32-byte link key: mode 0600, or with\n"
                 "                                          --group root:NAME mode 0640 (deploy: --group teleop)\n"
                 "       teleop-keygen --check FILE         verify a key file as teleopd will; prints its owner,\n"
                 "                                          mode and fingerprint (compare the two boxes)\n"
                 "       teleop-keygen --help | --version\n"
                 "rule: %s\n",
                 teleop::link::kKeyRule);
    return code;
}

std::string owner_text(const struct stat& st) {
    const passwd* pw = getpwuid(st.st_uid);
    const group* gr = getgrgid(st.st_gid);
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    return (pw ? std::string(pw->pw_name) : std::to_string(st.st_uid)) + ":" +
           (gr ? std::string(gr->gr_name) : std::to_string(st.st_gid)) + " " + mode;
}

int check(const std::string& path) {
    teleop::link::Key key;
    std::string err;
    if (!teleop::link::load_key_file(path, &key, &err)) {
        std::fprintf(stderr, "teleop-keygen: %s\n", err.c_str());
        return 1;
    }
    struct stat st {};
    ::stat(path.c_str(), &st);
    std::printf("%s: ok (32 bytes, %s), fingerprint %s\n", path.c_str(), owner_text(st).c_str(),
                teleop::link::key_fingerprint(key).c_str());
    return 0;
}

int generate(const std::string& path, const char* group_name) {
    gid_t gid = 0;
    if (group_name != nullptr) {
        const group* g = getgrnam(group_name);
        if (g == nullptr) {
            std::fprintf(stderr, "teleop-keygen: no group %s (make install creates teleop with systemd-sysusers)\n", group_name);
            return 1;
        }
        gid = g->gr_gid;
    }
    ::umask(077);
    std::string err;
    if (!teleop::link::write_key_file(path, &err)) {
        std::fprintf(stderr, "teleop-keygen: %s\n", err.c_str());
        return 1;
    }
    if (group_name != nullptr && (::chown(path.c_str(), 0, gid) != 0 || ::chmod(path.c_str(), 0640) != 0)) {
        std::perror(("teleop-keygen: " + path + ": chown root:" + group_name).c_str());
        ::unlink(path.c_str());
        return 1;
    }
    std::printf("wrote a 32-byte link key to %s (%s)\n"
                "install the same file on the other box, e.g.: scp -p %s root@OTHER:%s\n"
                "then there: chown root:teleop %s && chmod 0640 %s; teleop-keygen --check %s on both\n",
                path.c_str(), group_name ? ("root:" + std::string(group_name) + " 0640").c_str() : "mode 0600",
                path.c_str(), path.c_str(), path.c_str(), path.c_str(), path.c_str());
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    const std::string a1 = argc > 1 ? argv[1] : "";
    if (argc == 2 && (a1 == "--help" || a1 == "-h")) return usage(stdout, 0);
    if (argc == 2 && a1 == "--version") return std::printf("%s\n", kVersion) < 0;
    if (argc == 3 && a1 == "--check") return check(argv[2]);
    if (argc == 4 && a1 == "--group") return generate(argv[3], argv[2]);
    if (argc == 2 && a1[0] != '-') return generate(a1, nullptr);
    return usage(stderr, 2);
}
