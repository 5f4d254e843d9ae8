// The layer check (tools/layers.sh) on a copy of the tree: the tree as it is passes, and each rule
// fails on an include planted against it, naming the file, the line and the include.
#include <array>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "tests/support/cmocka.hpp"  // last: it defines fail()

namespace {

std::string g_root;  // the source tree: build/<variant>/tests/X or build/tests/X lives under it
std::string g_copy;  // a scratch copy of rt/ ipc/ control/ drivers/ and tools/layers.sh

struct Run {
    int status = -1;
    std::string out;
};

Run sh(const std::string& cmd) {
    Run r;
    FILE* p = popen((cmd + " 2>&1").c_str(), "r");
    if (!p) fail_msg("cannot run %s", cmd.c_str());
    std::array<char, 512> buf{};
    while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
    const int st = pclose(p);
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return r;
}

Run layers() { return sh("bash " + g_copy + "/tools/layers.sh " + g_copy); }

int count_lines(const std::string& path) {
    std::ifstream in(path);
    int n = 0;
    for (std::string l; std::getline(in, l);) ++n;
    return n;
}

// Appends `line` to `rel` in the copy (creating it), returns the line number it landed on.
int plant(const std::string& rel, const std::string& line) {
    const std::string path = g_copy + "/" + rel;
    const int n = count_lines(path) + 1;
    std::ofstream(path, std::ios::app) << line << "\n";
    return n;
}

void restore(const std::string& rel) {
    const std::string src = g_root + "/" + rel, dst = g_copy + "/" + rel;
    if (access(src.c_str(), F_OK) == 0) sh("cp '" + src + "' '" + dst + "'");
    else std::remove(dst.c_str());
}

// The planted include fails the check, and the message names file:line, the include and the rule.
void expect_violation(const std::string& rel, const std::string& include, const char* rule) {
    const int line = plant(rel, "#include " + include);
    const Run r = layers();
    restore(rel);
    const std::string want = rel + ":" + std::to_string(line) + ": #include " + include + ": " + rule + ":";
    if (r.status != 1 || ("\n" + r.out).find("\n" + want) == std::string::npos)
        fail_msg("planted %s in %s: exit %d (want 1), output:\n%s\nwanted a line starting: %s", include.c_str(),
                 rel.c_str(), r.status, r.out.c_str(), want.c_str());
}

int setup(void**) {
    char exe[PATH_MAX] = {};
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    const std::string p(exe, n > 0 ? static_cast<std::size_t>(n) : 0);
    g_root = p.substr(0, p.rfind("/build/"));
    char d[] = "/tmp/test_layers.XXXXXX";
    if (!mkdtemp(d)) return -1;
    g_copy = d;
    const Run r = sh("cd '" + g_root + "' && cp -r rt ipc control drivers '" + g_copy + "/' && mkdir '" + g_copy +
                     "/tools' && cp tools/layers.sh '" + g_copy + "/tools/'");
    if (r.status != 0) std::fprintf(stderr, "cannot copy the tree from %s: %s\n", g_root.c_str(), r.out.c_str());
    return r.status == 0 ? 0 : -1;
}

int teardown(void**) {
    if (!g_copy.empty()) sh("rm -rf '" + g_copy + "'");
    return 0;
}

}  // namespace

static void the_tree_passes(void**) {
    const Run r = layers();
    if (r.status != 0) fail_msg("layers on the tree: exit %d\n%s", r.status, r.out.c_str());
    assert_true(r.out.find(" 0 violations") != std::string::npos);
}

static void product_code_never_includes_the_world(void**) {
    expect_violation("control/kp.hpp", "\"drivers/hand_emu/hand_emu.hpp\"", "world-free");
    expect_violation("drivers/falcon/planted.hpp", "\"drivers/falcon_emu/falcon_emulator.hpp\"", "world-free");
    expect_violation("ipc/planted.cpp", "\"world/world.hpp\"", "world-free");
    expect_violation("rt/planted.hpp", "\"rt/world/objects.hpp\"", "world-free");
}

static void control_includes_only_std_eigen_and_itself(void**) {
    expect_violation("control/planted.hpp", "<unistd.h>", "control-pure");
    expect_violation("control/planted.hpp", "\"rt/time.hpp\"", "control-pure");
    expect_violation("control/planted.hpp", "<toml++/toml.hpp>", "control-pure");
}

static void drivers_and_ipc_take_only_rt_vocabulary(void**) {
    expect_violation("drivers/can/bus.hpp", "\"rt/histogram.hpp\"", "rt-vocabulary");
    expect_violation("ipc/link/planted.hpp", "\"rt/loop_counters.hpp\"", "rt-vocabulary");
}

static void rt_substrate_knows_no_application(void**) {
    expect_violation("rt/periodic_runner.cpp", "\"rt/app/messages.hpp\"", "rt-substrate");
    expect_violation("rt/config/planted.hpp", "\"rt/teleopd/box.hpp\"", "rt-substrate");
}

static void commented_includes_and_allowed_ones_pass(void**) {
    plant("control/planted.hpp", "// #include \"drivers/hand_emu/hand_emu.hpp\"");
    plant("control/planted.hpp", "#include <Eigen/Dense>");
    plant("drivers/can/planted.hpp", "#include \"rt/step.hpp\"");
    plant("rt/world/planted.hpp", "#include \"rt/app/messages.hpp\"");  // the world stands on the product
    plant("rt/teleopd/planted.hpp", "#include \"rt/world/slave_world.hpp\"");
    const Run r = layers();
    restore("control/planted.hpp");
    restore("drivers/can/planted.hpp");
    restore("rt/world/planted.hpp");
    restore("rt/teleopd/planted.hpp");
    if (r.status != 0) fail_msg("exit %d\n%s", r.status, r.out.c_str());
}

// The application knows neither the world nor an emulator (issue 10 §1); teleopd, which
// assembles a box, reaches the emulators only through rt/world.
static void application_never_includes_the_world(void**) {
    expect_violation("rt/app/planted.hpp", "\"drivers/hand_emu/objects.hpp\"", "app-world-free");
    expect_violation("rt/app/hand_io.cpp", "\"rt/world/slave_world.hpp\"", "app-world-free");
    expect_violation("rt/teleopd/planted.hpp", "\"drivers/falcon_emu/falcon_emulator.hpp\"", "teleopd-via-world");
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_tree_passes),
        cmocka_unit_test(product_code_never_includes_the_world),
        cmocka_unit_test(control_includes_only_std_eigen_and_itself),
        cmocka_unit_test(drivers_and_ipc_take_only_rt_vocabulary),
        cmocka_unit_test(rt_substrate_knows_no_application),
        cmocka_unit_test(commented_includes_and_allowed_ones_pass),
        cmocka_unit_test(application_never_includes_the_world),
        cmocka_unit_test(the_tree_passes),  // every plant was removed again
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
