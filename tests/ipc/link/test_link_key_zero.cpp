// An all-zero key file is refused by load_key_file, the one reader of keys (teleopd at start and
// in --check, teleop-keygen, udp-relay), with a message naming the file.
#include <cstdlib>
#include <fcntl.h>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

#include "ipc/link/auth.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop::link;

namespace {

std::string write_key(const std::string& dir, const char* name, unsigned char fill, int nonzero_at) {
    const std::string path = dir + "/" + name;
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
    unsigned char bytes[kKeySize];
    for (unsigned char& b : bytes) b = fill;
    if (nonzero_at >= 0) bytes[nonzero_at] = 1;
    if (fd < 0 || ::write(fd, bytes, kKeySize) != static_cast<ssize_t>(kKeySize)) fail();
    ::close(fd);
    return path;
}

}  // namespace

static void all_zero_key_is_refused(void**) {
    char tmpl[] = "/tmp/test_link_key_zero.XXXXXX";
    assert_non_null(mkdtemp(tmpl));
    const std::string dir = tmpl;
    Key k;
    std::string err;
    const std::string zero = write_key(dir, "zero.key", 0, -1);
    assert_false(load_key_file(zero, &k, &err));
    assert_string_equal(err.c_str(), ("key file " + zero +
                                      ": all 32 bytes are zero, which is no secret; make a key with teleop-keygen "
                                      "(it refuses to overwrite: remove this file first)").c_str());
    // One non-zero byte anywhere, even the last, is a key (what a key is worth is not ours to judge).
    assert_true(load_key_file(write_key(dir, "last.key", 0, kKeySize - 1), &k, &err));
    assert_int_equal(k.data()[kKeySize - 1], 1);
    assert_true(load_key_file(write_key(dir, "ones.key", 0xff, -1), &k, &err));
    assert_int_equal(std::system(("rm -rf " + dir).c_str()), 0);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(all_zero_key_is_refused),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
