// The firmware's version, one home: every program's --version prints it the same way.
#pragma once

#include <cstdio>
#include <cstring>

namespace teleop {

inline constexpr const char* kVersion = "0.13";

// `PROGRAM --version`: prints "PROGRAM (teleop firmware) VERSION" and returns true (the program
// then exits 0 without doing anything else).
inline bool answered_version(int argc, char** argv, const char* program) {
    if (argc < 2 || std::strcmp(argv[1], "--version") != 0) return false;
    std::printf("%s (teleop firmware) %s\n", program, kVersion);
    return true;
}

// `PROGRAM --help` prints `usage` to stdout, `PROGRAM --version` the version line; either returns
// true (the program then exits 0). For programs whose own parser has no --help.
inline bool answered_help_or_version(int argc, char** argv, const char* program, const char* usage) {
    if (answered_version(argc, argv, program)) return true;
    if (argc < 2 || std::strcmp(argv[1], "--help") != 0) return false;
    std::fputs(usage, stdout);
    return true;
}

}  // namespace teleop
