// The instance locks: a held claim refuses a second holder and names the first one's pid; a set
// of claims is all or none; a released claim can be taken again; odd keys make safe file names.
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "rt/instance_lock.hpp"

#include "tests/support/cmocka.hpp"  // last: cmocka.h defines macros such as fail()

using namespace teleop::rt;

namespace {

// A directory of its own, removed with everything in it at the end of the test.
struct ScratchDir {
    std::string path;
    ScratchDir() {
        char d[] = "/tmp/test_rt_instance_lock_XXXXXX";
        if (mkdtemp(d) != nullptr) path = d;
    }
    ~ScratchDir() {
        std::error_code ignored;
        if (!path.empty()) std::filesystem::remove_all(path, ignored);
    }
};

}  // namespace

static void a_held_claim_names_its_holder(void**) {
    const ScratchDir scratch;
    const std::string& dir = scratch.path;
    std::string err;
    pid_t holder = 0;
    auto first = InstanceLock::acquire(dir, {{"can-can0", "the hand's CAN interface can0"}}, &err, &holder);
    assert_non_null(first.get());
    // flock belongs to the open file: a second open in this same process is a second holder
    auto second = InstanceLock::acquire(dir, {{"can-can0", "the hand's CAN interface can0"}}, &err, &holder);
    assert_null(second.get());
    assert_int_equal(holder, getpid());
    const std::string want = "the hand's CAN interface can0 is in use by pid " + std::to_string(getpid()) + " (lock " +
                             dir + "/can-can0.lock)";
    if (err.find(want) == std::string::npos) fail_msg("got: %s\nwanted: %s", err.c_str(), want.c_str());
    first.reset();  // released: the next one gets it
    second = InstanceLock::acquire(dir, {{"can-can0", "the hand's CAN interface can0"}}, &err, &holder);
    assert_non_null(second.get());
}

static void claims_are_all_or_none(void**) {
    const ScratchDir scratch;
    const std::string& dir = scratch.path;
    std::string err;
    pid_t holder = 0;
    auto a = InstanceLock::acquire(dir, {{"telemetry-slave", "segment"}}, &err, &holder);
    assert_non_null(a.get());
    auto b = InstanceLock::acquire(dir, {{"can-can1", "can1"}, {"telemetry-slave", "segment"}}, &err, &holder);
    assert_null(b.get());
    assert_non_null(strstr(err.c_str(), "segment is in use by pid"));
    // can1, taken before the conflict, was released with the failed attempt
    auto c = InstanceLock::acquire(dir, {{"can-can1", "can1"}}, &err, &holder);
    assert_non_null(c.get());
}

static void keys_become_safe_file_names(void**) {
    assert_string_equal(InstanceLock::path_for("/run/teleop", "canlog-/var/log/teleop/can.log").c_str(),
                        "/run/teleop/canlog-_var_log_teleop_can.log.lock");
    const std::string longer = InstanceLock::path_for("/d", "canlog-" + std::string(300, 'x'));
    assert_true(longer.size() < 200);
    assert_true(longer != InstanceLock::path_for("/d", "canlog-" + std::string(301, 'x')));
}

static void an_unusable_directory_is_an_error_not_a_holder(void**) {
    std::string err;
    pid_t holder = 0;
    auto l = InstanceLock::acquire("/proc/no-such-dir/locks", {{"x", "x"}}, &err, &holder);
    assert_null(l.get());
    assert_int_equal(holder, -1);
    assert_non_null(strstr(err.c_str(), "TELEOP_LOCK_DIR"));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_held_claim_names_its_holder),
        cmocka_unit_test(claims_are_all_or_none),
        cmocka_unit_test(keys_become_safe_file_names),
        cmocka_unit_test(an_unusable_directory_is_an_error_not_a_holder),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
