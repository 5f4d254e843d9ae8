// End-to-end K_s accuracy as a rate (issue 10 §5): the whole rig in lockstep runs the paper's
// Exp. 2 protocol on the four objects (tests/system/test_sys_lockstep.cpp, exp2_four_objects) over a
// sweep of seeds (sensor noise), and counts the trials whose pre-contact converged (k_p set, within
// the scripted operator's 3 attempts) with K_s within 10 % of the truth.
//
// The bound: at least all seeds but one succeed (>= 19 of 20). Why, from the mechanism
// (docs/estimator.md "Confidence and the converged flag"): K_s is valid only when the 1-sigma of the
// three-finger mean is <= 5 %, so a valid K_s is within +-9.8 % at 95 % even at the bar; the rig's
// means sit at 2-4 % (10 % is then >= 2.5 sigma) and the bar is met on the first attempt, so the
// failures left are the Gaussian tail, a fraction of a per cent per trial: <= 1 in 80 trials. Measured
// 80/80 trials on seeds 1-20 and on 101-120 (worst error 7.5 % and 9.4 %); before the mean was judged
// instead of each finger, 76/80 on 1-20 (tennis ball: 2 not converged, 2 at +11.5 / +11.7 %).
//
// Runtime (measured on the shared 2-core box): 20 seeds take 27-49 s in the default build; under
// ASan a seed takes ~3 s, so 20 would add a minute: ASan runs 4 seeds (12 s) with the same bound
// (all but one). SYS_SWEEP_FIRST=N starts the sweep at seed N (default 1).
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "control/config.hpp"

#include "tests/support/objects_file.hpp"
#include "tests/system/sys_rig.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;

namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr unsigned kSeeds = 4;  // reduced under ASan: ~12 s
#else
constexpr unsigned kSeeds = 20;
#endif
constexpr double kKsTolerance = 0.10;
const char* const kObjects[] = {"plush-doll", "ocean-ball", "tennis-ball", "toy-egg"};

struct Tally {
    unsigned trials = 0, trials_ok = 0, seeds_ok = 0, retries = 0, not_converged = 0;
    double worst_error = 0.0;  // |K_s - truth| / truth over the converged trials
    double true_precontact_max = 0.0;
};

// One seed's four trials; true when every one succeeded.
bool run_seed(unsigned seed, Tally& t) {
    sys_test::Rig rig;
    const bool built = rig.build(R"(["plush-doll", "ocean-ball", "tennis-ball", "toy-egg"])", 4, "", "", seed);
    if (!built) std::fprintf(stderr, "build: %s\n", rig.error.c_str());
    assert_true(built);
    const bool done = rig.run(200 * rt::kSecond);
    const world::DemoOperator& op = rig.boxes.demo();
    const control::MappingConfig mapping;
    bool all = done && op.trials_done() == 4;
    for (int i = 0; i < 4; ++i) {
        const world::TrialResult& r = op.result(i);
        const double truth = mapping.ks_to_paper(test::object(kObjects[i]).k);
        const double err = (r.ks_paper - truth) / truth;
        const bool converged = r.done && r.precontact == control::PreContactState::kp_set;
        const bool ok = converged && std::fabs(err) < kKsTolerance;
        ++t.trials;
        t.trials_ok += ok ? 1u : 0u;
        t.not_converged += converged ? 0u : 1u;
        t.retries += r.attempts > 1 ? static_cast<unsigned>(r.attempts - 1) : 0u;
        if (converged && std::fabs(err) > t.worst_error) t.worst_error = std::fabs(err);
        std::printf("seed %3u trial %d %-11s %-8s K_s %6.1f truth %6.1f error %+5.1f%% attempts %d%s\n", seed, i,
                    kObjects[i], control::to_string(r.precontact), r.ks_paper, truth, 100.0 * err, r.attempts,
                    ok ? "" : "  FAIL");
        all = all && ok;
    }
    const double f = rig.monitor.max_true_precontact_force;
    t.true_precontact_max = f > t.true_precontact_max ? f : t.true_precontact_max;
    return all;
}

void ks_accuracy_over_seeds(void**) {
    unsetenv("SYS_SEED");  // the rig's single-seed override would make every run the same seed
    unsigned first = 1;
    if (const char* s = std::getenv("SYS_SWEEP_FIRST")) first = static_cast<unsigned>(std::atoi(s));
    Tally t;
    for (unsigned seed = first; seed < first + kSeeds; ++seed) t.seeds_ok += run_seed(seed, t) ? 1u : 0u;
    std::printf("sweep_seeds: %u-%u\n", first, first + kSeeds - 1);
    std::printf("sweep_seeds_ok: %u/%u\n", t.seeds_ok, kSeeds);
    std::printf("sweep_trials_ok: %u/%u\n", t.trials_ok, t.trials);
    std::printf("sweep_not_converged: %u\n", t.not_converged);
    std::printf("sweep_precontact_retries: %u\n", t.retries);
    std::printf("sweep_worst_ks_error_pct: %.1f\n", 100.0 * t.worst_error);
    std::printf("sweep_true_precontact_max_n: %.3f\n", t.true_precontact_max);
    std::printf("sweep_bound: seeds_ok >= %u of %u\n", kSeeds - 1, kSeeds);
    assert_true(t.seeds_ok + 1 >= kSeeds);
    assert_true(t.true_precontact_max <= 2.0 + 0.10);  // the guard's stated bound still holds
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(ks_accuracy_over_seeds)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
