// Every program the tree builds answers --help and --version with exit 0, at once, and does
// nothing else (teleop-demo used to run the demo, the benchmarks their benchmark).
#include <dirent.h>
#include <string>
#include <vector>

#include "tests/deploy/deploy_stage.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

namespace {

void every_program_answers_help_and_version(void**) {
    const std::string dir = sys_test::repo_root() + "/build/bin";
    std::vector<std::string> names;
    if (DIR* d = opendir(dir.c_str())) {
        while (const dirent* e = readdir(d))
            if (e->d_name[0] != '.') names.push_back(e->d_name);
        closedir(d);
    }
    assert_true(names.size() >= 15);
    for (const std::string& p : names) {
        for (const char* opt : {"--help", "--version"}) {
            std::string out;
            // 10 s: a program that starts its work instead of answering is stopped and fails here
            const int rc = deploy_test::sh("timeout 10 " + dir + "/" + p + " " + opt + " </dev/null", &out);
            if (rc != 0 || out.empty() || (opt[2] == 'v' && out.find(p) == std::string::npos) ||
                (opt[2] == 'h' && out.find("usage") == std::string::npos))
                fail_msg("%s %s: exit %d, output:\n%s", p.c_str(), opt, rc, out.c_str());
        }
    }
}

}  // namespace

int main() {
    const CMUnitTest tests[] = {cmocka_unit_test(every_program_answers_help_and_version)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
