// teleop-experiment: the paper's Exp. 1 and Exp. 2 (§4) with simulated participants on the full
// stack in lockstep (issue 11 §3-5; docs/experiments.md).
//   teleop-experiment exp1|exp2|all [--participants N] [--large N] [--seed S] [--out DIR]
//                     [--jobs W] [--bank-seeds N] [--no-sweeps] [--sigma X] [--objects FILE]
//                     [--staircase-start DELTA_KP] [--no-delay-sweep]
//   teleop-experiment analyse [--out DIR]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tests/support/objects_file.hpp"
#include "tools/teleop-experiment/analyse.hpp"
#include "tools/teleop-experiment/experiment_run.hpp"

#include "rt/version.hpp"

using namespace teleop::experiment_tool;

namespace {

constexpr const char* kUsage =
    "usage: teleop-experiment exp1|exp2|all|analyse [--participants N] [--large N] [--seed S]\n"
    "       [--out DIR] [--jobs W] [--bank-seeds N] [--no-sweeps] [--sigma X] [--objects FILE]\n"
    "       [--staircase-start DELTA_KP] [--no-delay-sweep]\n"
    "  the paper's Exp. 1 and Exp. 2 with simulated participants on the full stack in lockstep,\n"
    "  or the analysis of recorded session directories (docs/experiments.md)\n";

int usage() {
    std::fputs(kUsage, stderr);
    return 64;
}

bool number(const char* s, double lo, double hi, double* out) {
    char* end = nullptr;
    const double v = std::strtod(s, &end);
    if (end == s || *end != '\0' || !(v >= lo && v <= hi)) return false;
    *out = v;
    return true;
}

}  // namespace

int main(int argc, char** argv) {
    if (teleop::answered_help_or_version(argc, argv, "teleop-experiment", kUsage)) return 0;
    if (argc < 2) return usage();
    RunOptions o;
    o.command = argv[1];
    if (o.command != "exp1" && o.command != "exp2" && o.command != "all" && o.command != "analyse") return usage();
    o.objects_file = teleop::test::objects_file();
    o.out = teleop::test::source_tree() + "/build/experiments";
    o.jobs = static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN));
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        double v = 0;
        auto value = [&](double lo, double hi) {
            if (i + 1 >= argc || !number(argv[i + 1], lo, hi, &v)) {
                std::fprintf(stderr, "teleop-experiment: %s needs a number in [%g, %g]\n", a.c_str(), lo, hi);
                std::exit(64);
            }
            ++i;
            return v;
        };
        if (a == "--participants") o.participants = static_cast<int>(value(0, 1000));
        else if (a == "--large") o.large = static_cast<int>(value(0, 100000));
        else if (a == "--seed") o.seed = static_cast<unsigned>(value(1, 4e9));
        else if (a == "--jobs") o.jobs = static_cast<int>(value(1, 256));
        else if (a == "--bank-seeds") o.bank_seeds = static_cast<int>(value(1, 100));
        else if (a == "--sigma") o.sigma = value(0, 10);
        else if (a == "--staircase-start") o.staircase_start = value(0, 560);
        else if (a == "--no-sweeps") o.sweeps = false;
        else if (a == "--no-delay-sweep") o.delay_sweep = false;
        else if (a == "--out" && i + 1 < argc) o.out = argv[++i];
        else if (a == "--objects" && i + 1 < argc) o.objects_file = argv[++i];
        else {
            std::fprintf(stderr, "teleop-experiment: unknown or incomplete option %s\n", a.c_str());
            return usage();
        }
    }
    mkdir(o.out.c_str(), 0755);
    const auto t0 = std::chrono::steady_clock::now();
    std::string error;
    if (o.command != "analyse" && !run_experiments(o, &error)) {
        std::fprintf(stderr, "teleop-experiment: %s\n", error.c_str());
        return 1;
    }
    teleop::experiment::Summary sum;
    if (!analyse(o.out, &sum, &error)) {
        std::fprintf(stderr, "teleop-experiment: %s\n", error.c_str());
        return 1;
    }
    rusage self{}, kids{};
    getrusage(RUSAGE_SELF, &self);
    getrusage(RUSAGE_CHILDREN, &kids);
    auto cpu = [](const rusage& r) { return r.ru_utime.tv_sec + r.ru_stime.tv_sec + 1e-6 * (r.ru_utime.tv_usec + r.ru_stime.tv_usec); };
    sum.add("run_wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1);
    sum.add("run_cpu_s", cpu(self) + cpu(kids), 1);
    sum.write(o.out + "/summary.txt");
    sum.print(stdout);
    std::printf("(sessions: %s/sessions-rig/, model rows: %s/trials_model.csv, summary: %s/summary.txt)\n", o.out.c_str(), o.out.c_str(), o.out.c_str());
    return 0;
}
