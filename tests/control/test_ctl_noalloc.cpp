// After construction nothing in the control core allocates: a global operator new that counts,
// armed around 5000 full three-finger control ticks (touches, first-touch replay, estimates,
// k_p decisions, pre-contact restarts included).
#include <cstdlib>
#include <new>
#include <vector>

#include "tests/control/control_loop.hpp"
#include "tests/support/cmocka.hpp"

namespace {
bool g_armed = false;
long g_allocations = 0;
}  // namespace

void* operator new(std::size_t n) {
    if (g_armed) ++g_allocations;
    if (void* p = std::malloc(n ? n : 1)) return p;
    throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace teleop::control;
using namespace teleop::control::testdata;

namespace {

void control_tick_does_not_allocate(void**) {
    std::array<std::vector<PreContactRun::Sample>, kFingers> rec;
    for (std::size_t f = 0; f < 3; ++f) {
        PreContactRun run(kOceanBall, 40 + f);
        for (int i = 0; i < run.ticks(); ++i) rec[f].push_back(run.sample(i));
    }
    ControlConfig cfg;
    Core core(cfg);
    const std::size_t len = std::min({rec[0].size(), rec[1].size(), rec[2].size()});
    g_armed = true;
    for (int i = 0; i < 5000; ++i) {
        const std::size_t j = static_cast<std::size_t>(i) % len;
        core.tick({&rec[0][j], &rec[1][j], &rec[2][j]}, 1e-5 * (i % 1000));
    }
    g_armed = false;
    assert_int_equal(g_allocations, 0);
    assert_true(core.est[0].counters().replayed > 0);  // the replay path ran
    assert_true(core.det[0].touches() > 0);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(control_tick_does_not_allocate)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
