// teleop-soak (`make soak`, lockstep half): the whole rig in lockstep (both boxes, the in-memory
// link, the emulated devices, the scripted Exp. 2 operator) for --ticks 1 ms ticks of virtual time,
// in rounds of 12 trials on a fresh rig each, cycling the objects. The process
// stays the same, so what a round leaves behind adds up: RSS and open descriptors are read after
// every round and must not grow after the warm-up round; every trial must succeed (done, pre-contact
// set k_p, three squeezes); the loops' overruns and the link's drops are summed and printed.
// Exit 0 only if all of that holds.
#include <dirent.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "control/config.hpp"
#include "rt/lockstep_runner.hpp"
#include "rt/version.hpp"
#include "rt/world/lockstep_rig.hpp"
#include "tests/support/objects_file.hpp"

using namespace teleop;

namespace {

long rss_kb() {
    std::FILE* f = std::fopen("/proc/self/status", "r");
    long kb = -1;
    char line[256];
    while (f && std::fgets(line, sizeof line, f))
        if (std::strncmp(line, "VmRSS:", 6) == 0) kb = std::atol(line + 6);
    if (f) std::fclose(f);
    return kb;
}

int open_fds() {
    DIR* d = opendir("/proc/self/fd");
    int n = 0;
    while (d && readdir(d)) ++n;
    if (d) closedir(d);
    return n - 3;  // ".", "..", and the directory's own descriptor
}

const char* kObjects[] = {"plush-doll", "ocean-ball", "tennis-ball", "toy-egg", "water-bottle"};

std::string object_list(int round, int trials) {
    std::string s = "[";
    for (int i = 0; i < trials; ++i) s += std::string(i ? ", " : "") + "\"" + kObjects[(round + i) % 5] + "\"";
    return s + "]";
}

}  // namespace

int main(int argc, char** argv) {
    if (teleop::answered_help_or_version(argc, argv, "teleop-soak",
                                         "usage: teleop-soak [--ticks N]\n  N ticks (default 10^7) of the lockstep rig cycling objects: RSS, fds, trials, overruns (make soak)\n"))
        return 0;
    long long ticks = 10'000'000;
    for (int i = 1; i + 1 < argc; i += 2)
        if (std::strcmp(argv[i], "--ticks") == 0) ticks = std::atoll(argv[i + 1]);
    // 12 trials on a 16-name list: a pre-contact tried again takes the next name (the emulated
    // world places an object per pre-contact), so the list needs room for retries.
    constexpr int kTrials = 12, kListed = world::kMaxTrials;
    long long done_ticks = 0;
    long rss_warm = -1, rss_max = 0;
    int fds_warm = -1, fds_max = 0, round = 0, trials = 0, failed = 0;
    unsigned long long overruns = 0, drops = 0, losses = 0;
    while (done_ticks < ticks) {
        world::LockstepRig rig;
        world::RigSpec spec;
        spec.seed = static_cast<unsigned>(round + 1);
        spec.objects = object_list(round, kListed);
        spec.objects_file = test::objects_file();
        spec.trials = kTrials;
        std::string err;
        if (!rig.build(spec, &err)) { std::fprintf(stderr, "teleop-soak: build: %s\n", err.c_str()); return 1; }
        rt::LockstepRunner runner(42);
        const rt::StepLoop w = rig.wire_loop();
        runner.add(*w.step, w.config);
        for (auto& l : rig.slave_loops()) runner.add(*l.step, l.config);
        for (auto& l : rig.master_loops()) runner.add(*l.step, l.config);
        const std::size_t loops = 1 + rig.slave_loops().size() + rig.master_loops().size();
        long long t = 0;
        const long long budget = static_cast<long long>(kTrials) * 45'000;  // the operator's timeout is 40 s a trial
        while (!rig.demo().finished() && t < budget && done_ticks + t < ticks) {
            runner.run_for(100 * rt::kMillisecond);
            t += 100;
        }
        done_ticks += t;
        const world::DemoOperator& op = rig.demo();
        int attempts = 0;  // pre-contacts tried: each takes the list's next object
        for (int i = 0; i < op.trials_done(); ++i) attempts += op.result(i).attempts;
        for (int i = 0; i < op.trials_done(); ++i) {
            const world::TrialResult& r = op.result(i);
            const bool ok = r.done && r.precontact == control::PreContactState::kp_set && r.squeezes == 3;
            ++trials;
            if (!ok) {
                ++failed;
                std::printf("round %d trial %d FAILED: %s pre-contact %s, abort %s, %d squeezes, %d attempts\n", round, i,
                            r.done ? "done" : "timed out", control::to_string(r.precontact), control::to_string(r.abort),
                            r.squeezes, r.attempts);
            }
        }
        for (std::size_t i = 0; i < loops; ++i) overruns += runner.counters(i).overruns.load();
        drops += rig.master().link().counters().total_drops() + rig.slave().link().counters().total_drops();
        losses += rig.master().link().counters().losses.load() + rig.slave().link().counters().losses.load();
        const long rss = rss_kb();
        const int fds = open_fds();
        if (round == 0) { rss_warm = rss; fds_warm = fds; }
        if (round > 0 && rss > rss_max) rss_max = rss;
        if (round > 0 && fds > fds_max) fds_max = fds;
        std::printf("round %d: %lld ticks (%.0f s virtual), %d trials, %d pre-contact attempts on %d listed objects%s, "
                    "operator's phase at the end %s, RSS %ld kB, %d fds\n",
                    round, t, t / 1000.0, op.trials_done(), attempts, kListed,
                    attempts >= kListed ? " (the list ran out: later trials had no object)" : "", op.phase_name(), rss, fds);
        std::fflush(stdout);
        ++round;
    }
    const bool steady = round < 2 || (rss_max <= rss_warm + 256 && fds_max <= fds_warm);
    std::printf("soak lockstep: %lld ticks in %d rounds, %d trials (%d failed), overruns %llu, link drops %llu, "
                "link losses %llu, RSS after warm-up %ld kB -> max %ld kB, fds %d -> max %d: %s\n",
                done_ticks, round, trials, failed, overruns, drops, losses, rss_warm, rss_max, fds_warm, fds_max,
                steady && failed == 0 ? "PASS" : "FAIL");
    return steady && failed == 0 ? 0 : 1;
}
