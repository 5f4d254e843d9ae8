// Key files, tags, key derivation and the replay window.
#include "tests/support/cmocka.hpp"

#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

#include "ipc/link/auth.hpp"
#include "ipc/link/replay.hpp"

using namespace teleop::link;

namespace {

std::string g_dir;

int make_dir(void**) {
    char tmpl[] = "/tmp/test_link_auth.XXXXXX";
    if (!mkdtemp(tmpl)) return -1;
    g_dir = tmpl;
    return 0;
}

int remove_dir(void**) {
    return std::system(("rm -rf " + g_dir).c_str()) == 0 ? 0 : -1;
}

std::string write_file(const char* name, std::size_t size, mode_t mode) {
    const std::string path = g_dir + "/" + name;
    ::unlink(path.c_str());
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    std::string bytes(size, 'k');
    if (::write(fd, bytes.data(), size) != static_cast<ssize_t>(size)) fail();
    ::fchmod(fd, mode);
    ::close(fd);
    return path;
}

bool has(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }

}  // namespace

static void keygen_then_load(void**) {
    const std::string path = g_dir + "/gen.key";
    std::string err;
    assert_true(write_key_file(path, &err));
    struct stat st {};
    assert_int_equal(::stat(path.c_str(), &st), 0);
    assert_int_equal(st.st_mode & 0777, 0600);
    assert_int_equal(st.st_size, 32);
    Key k;
    assert_true(load_key_file(path, &k, &err));
    assert_false(write_key_file(path, &err));  // never overwrites
    assert_true(has(err, "refusing to overwrite"));
}

static void key_file_errors(void**) {
    Key k;
    std::string err;
    assert_false(load_key_file(g_dir + "/missing.key", &k, &err));
    assert_true(has(err, "cannot open") && has(err, "teleop-keygen"));

    assert_false(load_key_file(write_file("open.key", 32, 0644), &k, &err));
    assert_true(has(err, "mode 0644") && has(err, "chown root:teleop") && has(err, "chmod 0640"));

    assert_false(load_key_file(write_file("groupw.key", 32, 0660), &k, &err));
    assert_true(has(err, "mode 0660") && has(err, "group write"));

    // group-readable only when root owns it (root:teleop 0640, the deployed rule)
    const bool root_owned = ::geteuid() == 0;
    assert_true(load_key_file(write_file("group.key", 32, 0640), &k, &err) == root_owned);
    if (!root_owned) assert_true(has(err, "mode 0640") && has(err, "root does not own"));

    assert_false(load_key_file(write_file("short.key", 31, 0600), &k, &err));
    assert_true(has(err, "31 bytes") && has(err, "exactly 32"));

    assert_false(load_key_file(write_file("long.key", 64, 0600), &k, &err));
    assert_true(has(err, "64 bytes"));

    assert_false(load_key_file(g_dir, &k, &err));
    assert_true(has(err, "not a regular file"));

    const std::string target = write_file("target.key", 32, 0600);
    const std::string link = g_dir + "/link.key";
    assert_int_equal(::symlink(target.c_str(), link.c_str()), 0);
    assert_false(load_key_file(link, &k, &err));
    assert_true(has(err, "symbolic links"));

    assert_true(load_key_file(target, &k, &err));
    assert_int_equal(k.data()[0], 'k');
}

static void tags_verify_and_reject(void**) {
    std::array<std::uint8_t, kKeySize> raw{};
    raw[0] = 1;
    const Key psk(raw);
    Packet p;
    p.header.kind = Kind::kHello;
    Bytes b;
    encode(p, b);
    const Key hk = derive_handshake_key(psk);
    sign(b, hk);
    assert_true(verify(b.data(), hk));
    assert_false(verify(b.data(), psk));  // the pre-shared key itself never signs
    for (std::size_t i = 0; i < kPacketSize; ++i) {
        Bytes c = b;
        c[i] ^= 0x40;
        assert_false(verify(c.data(), hk));
    }
}

// The precomputed-state Mac gives the very tags of crypto_auth.
static void mac_matches_crypto_auth(void**) {
    std::array<std::uint8_t, kKeySize> raw{};
    for (std::size_t i = 0; i < raw.size(); ++i) raw[i] = static_cast<std::uint8_t>(i * 13);
    const Key key(raw);
    const Mac mac(key);
    for (int n = 0; n < 50; ++n) {
        Packet p;
        p.header.seq = static_cast<std::uint64_t>(n) + 1;
        p.header.session = 5;
        p.command.finger[1] = n * 0.1;
        Bytes a, b;
        encode(p, a);
        b = a;
        sign(a, key);
        mac.sign(b);
        assert_memory_equal(a.data(), b.data(), kPacketSize);
        assert_true(mac.verify(a.data()));
        a[kPacketSize - 1] ^= 1;
        assert_false(mac.verify(a.data()));
    }
    Mac wiped(key);
    wiped.wipe();
    Bytes c;
    encode(Packet{}, c);
    mac.sign(c);
    assert_false(wiped.verify(c.data()));
}

static void sessions_differ_by_nonce(void**) {
    std::array<std::uint8_t, kKeySize> raw{};
    const Key psk(raw);
    Nonce a{}, b{}, c{};
    b[0] = 1;
    c[0] = 2;
    Key k1, k2, k3;
    std::uint64_t id1 = 0, id2 = 0, id3 = 0;
    derive_session(psk, a, b, &k1, &id1);
    derive_session(psk, a, c, &k2, &id2);
    derive_session(psk, a, b, &k3, &id3);
    assert_int_not_equal(id1, 0);
    assert_int_not_equal(id1, id2);
    assert_int_equal(id1, id3);
    assert_memory_not_equal(k1.data(), k2.data(), kKeySize);
    assert_memory_equal(k1.data(), k3.data(), kKeySize);
}

static void nonces_are_distinct_and_seedable(void**) {
    NonceSource s(7), t(7), u(8);
    const Nonce a = s.next(), b = s.next();
    assert_memory_not_equal(a.data(), b.data(), kNonceSize);
    assert_memory_equal(a.data(), t.next().data(), kNonceSize);
    assert_memory_not_equal(a.data(), u.next().data(), kNonceSize);
}

static void replay_window_classifies(void**) {
    ReplayWindow w(8);
    assert_int_equal(w.accept(1), ReplayVerdict::kFresh);
    assert_int_equal(w.accept(3), ReplayVerdict::kFresh);
    assert_int_equal(w.accept(2), ReplayVerdict::kReordered);  // late but never seen
    assert_int_equal(w.accept(2), ReplayVerdict::kReplayed);
    assert_int_equal(w.accept(3), ReplayVerdict::kReplayed);
    assert_int_equal(w.accept(0), ReplayVerdict::kStale);
    assert_int_equal(w.accept(20), ReplayVerdict::kFresh);
    assert_int_equal(w.check(13), ReplayVerdict::kReordered);  // 20 - 13 = 7 < 8: inside
    assert_int_equal(w.check(12), ReplayVerdict::kStale);      // 20 - 12 = 8: outside
    assert_int_equal(w.accept(13), ReplayVerdict::kReordered);
    assert_int_equal(w.accept(13), ReplayVerdict::kReplayed);
    assert_int_equal(w.highest(), 20);
    // check() does not record
    assert_int_equal(w.check(19), ReplayVerdict::kReordered);
    assert_int_equal(w.check(19), ReplayVerdict::kReordered);
    w.reset();
    assert_int_equal(w.accept(3), ReplayVerdict::kFresh);
}

// Bits reused after the window slides must not remember old sequence numbers.
static void replay_window_slides_cleanly(void**) {
    ReplayWindow w(ReplayWindow::kMaxSize);
    for (std::uint64_t s = 1; s <= 5000; s += 2) assert_int_equal(w.accept(s), ReplayVerdict::kFresh);
    // odd numbers seen, even numbers in the window never seen
    assert_int_equal(w.check(4998), ReplayVerdict::kReordered);
    assert_int_equal(w.check(4999), ReplayVerdict::kReplayed);
    assert_int_equal(w.check(4999 - 1024), ReplayVerdict::kStale);
    assert_int_equal(w.accept(100000), ReplayVerdict::kFresh);  // jump beyond the window
    assert_int_equal(w.check(99999), ReplayVerdict::kReordered);
    assert_int_equal(w.check(100000 - 1024 + 1), ReplayVerdict::kReordered);
    ReplayWindow tiny(0);  // clamped to 1
    assert_int_equal(tiny.size(), 1);
    assert_int_equal(tiny.accept(5), ReplayVerdict::kFresh);
    assert_int_equal(tiny.accept(4), ReplayVerdict::kStale);
}

// The top of the sequence space: seq 2^64 - 1 just ahead of the highest once hung accept() (its
// clearing loop's `s <= to` never failed); the alarm turns a hang into a failed suite.
static void replay_window_top_of_the_sequence_space(void**) {
    const std::uint64_t top = ~std::uint64_t{0};
    ReplayWindow w(64);
    alarm(10);
    assert_int_equal(w.accept(top - 10), ReplayVerdict::kFresh);
    assert_int_equal(w.accept(top), ReplayVerdict::kFresh);
    alarm(0);
    assert_int_equal(w.highest(), top);
    assert_int_equal(w.check(top - 5), ReplayVerdict::kReordered);
    assert_int_equal(w.check(top - 10), ReplayVerdict::kReplayed);
    assert_int_equal(w.check(top), ReplayVerdict::kReplayed);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(keygen_then_load),        cmocka_unit_test(key_file_errors),
        cmocka_unit_test(tags_verify_and_reject),  cmocka_unit_test(mac_matches_crypto_auth),  cmocka_unit_test(sessions_differ_by_nonce),
        cmocka_unit_test(nonces_are_distinct_and_seedable), cmocka_unit_test(replay_window_classifies),
        cmocka_unit_test(replay_window_slides_cleanly), cmocka_unit_test(replay_window_top_of_the_sequence_space),
    };
    return cmocka_run_group_tests(tests, make_dir, remove_dir);
}
