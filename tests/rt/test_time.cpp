// Seconds (config values, doubles) to loop time (integer nanoseconds) and back: a duration written
// in the config arrives as the nanoseconds it names, not one short of it.
#include <cstdint>
#include <initializer_list>

#include "rt/time.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop::rt;

// Every whole microsecond up to 10 s, written as seconds, converts to exactly its nanoseconds
// (0.000065 s * 1e9 is 64999.99999999999 in binary: truncating would give 64999 ns).
static void seconds_to_nanos_is_exact_for_microseconds(void**) {
    for (std::int64_t us = 0; us <= 10'000'000; ++us) {
        const double s = static_cast<double>(us) / 1e6;
        if (from_seconds(s) != us * kMicrosecond)
            fail_msg("from_seconds(%.9g) = %lld ns, want %lld", s, static_cast<long long>(from_seconds(s)),
                     static_cast<long long>(us * kMicrosecond));
        if (from_seconds(-s) != -us * kMicrosecond)
            fail_msg("from_seconds(%.9g) = %lld ns, want %lld", -s, static_cast<long long>(from_seconds(-s)),
                     static_cast<long long>(-us * kMicrosecond));
    }
}

// Loop times up to an hour survive the trip through seconds (what telemetry and reports print).
static void nanos_round_trip_through_seconds(void**) {
    for (Nanos t : {Nanos{1}, Nanos{999}, kMillisecond + 1, 1234 * kSecond + 567'891, 3600 * kSecond - 1})
        assert_int_equal(from_seconds(to_seconds(t)), t);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(seconds_to_nanos_is_exact_for_microseconds),
        cmocka_unit_test(nanos_round_trip_through_seconds),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
