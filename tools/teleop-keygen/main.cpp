// teleop-keygen FILE: writes the link's pre-shared key, 32 random bytes from libsodium's CSPRNG, to
// a new file with mode 0600 (never overwrites). teleop-keygen --check FILE loads a key file with the
// same checks teleopd applies (regular file, 32 bytes, mode 0600, owner).
#include <cstdio>
#include <string>
#include <sys/stat.h>

#include "ipc/link/auth.hpp"

int main(int argc, char** argv) {
    const bool check = argc == 3 && std::string(argv[1]) == "--check";
    if (!(argc == 2 && argv[1][0] != '-') && !check) {
        std::fprintf(stderr,
                     "usage: teleop-keygen FILE          write a new 32-byte link key (mode 0600)\n"
                     "       teleop-keygen --check FILE  verify a key file as teleopd will\n");
        return 2;
    }
    const std::string path = argv[argc - 1];
    std::string err;
    if (check) {
        teleop::link::Key key;
        if (!teleop::link::load_key_file(path, &key, &err)) {
            std::fprintf(stderr, "teleop-keygen: %s\n", err.c_str());
            return 1;
        }
        std::printf("%s: ok (32 bytes, mode 0600)\n", path.c_str());
        return 0;
    }
    ::umask(077);
    if (!teleop::link::write_key_file(path, &err)) {
        std::fprintf(stderr, "teleop-keygen: %s\n", err.c_str());
        return 1;
    }
    std::printf("wrote a 32-byte link key to %s (mode 0600)\n"
                "install the same file on the other box, e.g.: scp -p %s root@OTHER:/etc/teleop/link.key\n",
                path.c_str(), path.c_str());
    return 0;
}
