// Smoke suite for the build: time conversions.
#include "tests/support/cmocka.hpp"

#include "rt/time.hpp"

using namespace teleop::rt;

static void seconds_round_trip(void**) {
    assert_int_equal(from_seconds(1.5), 1'500'000'000);
    assert_true(to_seconds(kMillisecond) == 1e-3);
}

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(seconds_round_trip)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
