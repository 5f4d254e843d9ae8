// Disk full under the session recorder (issue 15's fault matrix): the sessions directory is a
// 16 kB tmpfs (root only; skipped otherwise), filled by another file just after the recorder's
// trials.csv has less room left in its last page than one row. The answer that does not fit is
// refused with the errno named (the station tells the browser "the answer was NOT recorded: ..."),
// the rows before it are intact, and once space is freed the next answer is recorded and a resumed
// session reads back every row: no torn row is left behind for the next append to run into.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "tools/station/session.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using teleop::experiment::TrialRecord;
using teleop::station::Session;

namespace {

std::string g_mnt;

long file_size(const std::string& p) {
    struct stat st{};
    return ::stat(p.c_str(), &st) == 0 ? static_cast<long>(st.st_size) : -1;
}

TrialRecord answer() {
    TrialRecord r;
    r.experiment = "exp2", r.phase = "identification", r.block = 1, r.mapping = "constant", r.object = "tennis-ball";
    r.kp_reference_deg_per_m = 400.0, r.kp_comparison_deg_per_m = NAN, r.ks_paper = 0.6;
    r.answer = "tennis-ball", r.correct = 1, r.response_s = 2.5;
    return r;
}

// Writes into `path` until the file system says no; the bytes written.
long fill(const std::string& path) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return -1;
    char block[512];
    std::memset(block, 'x', sizeof block);
    long total = 0;
    for (;;) {
        const ssize_t n = ::write(fd, block, sizeof block);
        if (n <= 0) break;
        total += n;
    }
    ::close(fd);
    return total;
}

int setup(void**) {
    char d[] = "/tmp/teleop-diskfull-XXXXXX";
    if (!mkdtemp(d)) return -1;
    g_mnt = d;
    return 0;
}
int teardown(void**) {
    std::system(("umount " + g_mnt + " 2>/dev/null; rm -rf " + g_mnt).c_str());
    return 0;
}

}  // namespace

static void a_full_disk_refuses_the_answer_loudly_and_loses_no_row(void**) {
    if (geteuid() != 0 || std::system(("mount -t tmpfs -o size=16k tmpfs " + g_mnt + " 2>/dev/null").c_str()) != 0) skip();
    std::string why;
    const teleop::station::SessionContext ctx{"hash", "test-revision", nlohmann::json::object()};
    nlohmann::json params = nlohmann::json::object();
    params["participant"] = "p1", params["experiment"] = "exp2", params["seed"] = 7u;
    std::optional<Session> s = Session::start(g_mnt, params, ctx, &why);
    if (!s) fail_msg("start: %s", why.c_str());
    const std::string csv = s->dir() + "/trials.csv";
    nlohmann::json written;
    // rows until the last page of trials.csv has less room than one more row
    long row = 0;
    int rows = 0;
    for (;;) {
        const long before = file_size(csv);
        if (!s->add_record(answer(), &written, &why)) fail_msg("trial %d: %s", rows + 1, why.c_str());
        ++rows;
        row = file_size(csv) - before;
        if (4096 - file_size(csv) % 4096 < row) break;
    }
    const long intact = file_size(csv);
    const long filler = fill(g_mnt + "/filler");
    assert_true(filler > 0);

    const bool ok = s->add_record(answer(), &written, &why);
    std::printf("disk full after %d rows (%ld bytes, filler %ld bytes): %s\n", rows, intact, filler,
                ok ? "RECORDED?" : why.c_str());
    assert_false(ok);
    assert_non_null(std::strstr(why.c_str(), "No space left on device"));
    assert_non_null(std::strstr(why.c_str(), "trials.csv"));
    assert_int_equal(file_size(csv), intact);  // the rows before it intact, nothing torn after them

    // space again: the next answer is trial rows + 1, and a resume reads every row back
    assert_int_equal(::unlink((g_mnt + "/filler").c_str()), 0);
    if (!s->add_record(answer(), &written, &why)) fail_msg("after freeing space: %s", why.c_str());
    assert_int_equal(written["trial"].get<int>(), rows + 1);
    std::optional<Session> again = Session::start(g_mnt, params, ctx, &why);
    if (!again) fail_msg("resume: %s", why.c_str());
    std::printf("resumed: %zu rows read back\n", again->recovered().size());
    assert_int_equal(again->recovered().size(), rows + 1);
    for (int i = 0; i <= rows; ++i) assert_int_equal(again->recovered()[static_cast<std::size_t>(i)].trial, i + 1);
}

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(a_full_disk_refuses_the_answer_loudly_and_loses_no_row, setup, teardown),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
