// The documents stand in the repository (issue 13): no page cites a path outside it (the
// session's shared/ folder, /work/...), every docs/ page or tools/deploy/ file a page names
// exists (the fact sheets in docs/sources/ cite other projects' paths: not checked), and docs/deploy.md names every file make install takes from tools/deploy/.
#include <cctype>
#include <cstring>
#include <dirent.h>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "tests/deploy/deploy_stage.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

namespace {

std::vector<std::string> listing(const std::string& dir, const std::string& suffix) {
    std::vector<std::string> out;
    if (DIR* d = opendir(dir.c_str())) {
        while (const dirent* e = readdir(d)) {
            const std::string n = e->d_name;
            if (n.size() > suffix.size() && n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0) out.push_back(n);
        }
        closedir(d);
    }
    return out;
}

bool exists(const std::string& p) {
    struct stat st {};
    return stat(p.c_str(), &st) == 0;
}

std::vector<std::string> pages() {
    const std::string root = sys_test::repo_root();
    std::vector<std::string> out{root + "/README.md"};
    for (const char* dir : {"/docs", "/docs/sources"})
        for (const std::string& n : listing(root + dir, ".md")) out.push_back(root + dir + "/" + n);
    return out;
}

// Where `what` starts a path in `l` (not inside a longer one), from `from`; npos if nowhere.
std::size_t path_at(const std::string& l, const std::string& what, std::size_t from = 0) {
    for (std::size_t i = l.find(what, from); i != std::string::npos; i = l.find(what, i + 1)) {
        const char before = i == 0 ? ' ' : l[i - 1];
        if (!std::isalnum(static_cast<unsigned char>(before)) && before != '/' && before != '_' && before != '-' && before != '.')
            return i;
    }
    return std::string::npos;
}

void no_page_cites_outside_the_repository(void**) {
    int n = 0;
    for (const std::string& p : pages()) {
        ++n;
        std::istringstream in(deploy_test::slurp(p));
        int line = 0;
        for (std::string l; std::getline(in, l);) {
            ++line;
            for (const char* outside : {"/work/", "shared/docs", "shared/seed", "shared/DESIGN", "../seed/", "../shared/"})
                if (path_at(l, outside) != std::string::npos)
                    fail_msg("%s:%d cites a path outside the repository: %s", p.c_str(), line, l.c_str());
        }
    }
    assert_true(n > 15);
}

void named_pages_and_deploy_files_exist(void**) {
    const std::string root = sys_test::repo_root();
    const auto is_path_char = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("_./@-", c); };
    for (const std::string& p : pages()) {
        if (p.find("/docs/sources/") != std::string::npos) continue;  // they cite other projects' paths
        const std::string text = deploy_test::slurp(p);
        for (const char* dir : {"docs/", "tools/deploy/"}) {
            for (std::size_t i = path_at(text, dir); i != std::string::npos; i = path_at(text, dir, i + 1)) {
                std::size_t e = i;
                while (e < text.size() && is_path_char(text[e])) ++e;
                std::string f = text.substr(i, e - i);
                while (!f.empty() && f.back() == '.') f.pop_back();  // the end of a sentence
                bool file = false;
                for (const char* ext : {".md", ".toml", ".service", ".rules", ".tmpfiles", ".sysusers"})
                    file = file || (f.size() > std::strlen(ext) && f.compare(f.size() - std::strlen(ext), std::strlen(ext), ext) == 0);
                if (file && !exists(root + "/" + f)) fail_msg("%s names %s, which is not in the repository", p.c_str(), f.c_str());
            }
        }
    }
}

void deploy_md_names_every_installed_deploy_file(void**) {
    const std::string root = sys_test::repo_root();
    const std::string deploy = deploy_test::slurp(root + "/docs/deploy.md");
    const std::string makefile = deploy_test::slurp(root + "/Makefile");
    for (const char* ext : {".service", ".rules", ".toml", ".tmpfiles", ".sysusers", "-setup"})
        for (const std::string& f : listing(root + "/tools/deploy", ext)) {
            if (f.rfind("demo-", 0) == 0) continue;  // the demo's, not the rig's
            if (deploy.find(f) == std::string::npos) fail_msg("docs/deploy.md does not name tools/deploy/%s", f.c_str());
        }
    assert_true(makefile.find("teleop-setup") != std::string::npos);
}

}  // namespace

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test(no_page_cites_outside_the_repository),
        cmocka_unit_test(named_pages_and_deploy_files_exist),
        cmocka_unit_test(deploy_md_names_every_installed_deploy_file),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
