// The one way suites and benches find the emulated world's objects: tools/deploy/objects.toml in
// the source tree the running binary was built in (build/.../X -> the tree above build/). A file
// that does not load stops the program with the loader's message: no suite runs on guessed numbers.
#pragma once

#include <climits>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <unistd.h>

#include "drivers/hand_emu/objects.hpp"

namespace teleop::test {

inline std::string source_tree() {
    char exe[PATH_MAX] = {};
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    const std::string p(exe, n > 0 ? static_cast<std::size_t>(n) : 0);
    const auto b = p.rfind("/build/");
    return b == std::string::npos ? std::string(".") : p.substr(0, b);
}

inline std::string objects_file() { return source_tree() + "/tools/deploy/objects.toml"; }

// Another object file of the tree (a set of its own, e.g. tests/control/objects-exponents.toml).
inline hand_emu::ObjectTable load_object_file(const std::string& relative) {
    hand_emu::ObjectTable t;
    std::string error;
    if (!hand_emu::load_objects(source_tree() + "/" + relative, &t, &error)) {
        std::fprintf(stderr, "%s\n", error.c_str());
        std::exit(1);
    }
    return t;
}

// The emulated world's objects, loaded once.
inline const hand_emu::ObjectTable& objects() {
    static const hand_emu::ObjectTable table = load_object_file("tools/deploy/objects.toml");
    return table;
}

// An object by name, from the world's file or another table; a name it lacks stops the program.
inline const hand_emu::HuntCrossley& object(std::string_view name, const hand_emu::ObjectTable& table = objects()) {
    const hand_emu::HuntCrossley* o = table.find(name);
    if (o == nullptr) {
        std::fprintf(stderr, "%s: no object '%.*s' (has: %s)\n", table.source().c_str(),
                     static_cast<int>(name.size()), name.data(), table.names().c_str());
        std::exit(1);
    }
    return *o;
}

}  // namespace teleop::test
