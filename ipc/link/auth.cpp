#include "ipc/link/auth.hpp"

#include <sodium.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace teleop::link {
namespace {

void keyed_hash(std::uint8_t* out, std::size_t out_len, const Key& key, const char* label,
                const std::uint8_t* extra, std::size_t extra_len) noexcept {
    crypto_generichash_state st;
    crypto_generichash_init(&st, key.data(), kKeySize, out_len);
    crypto_generichash_update(&st, reinterpret_cast<const unsigned char*>(label), std::strlen(label));
    if (extra_len > 0) crypto_generichash_update(&st, extra, extra_len);
    crypto_generichash_final(&st, out, out_len);
    sodium_memzero(&st, sizeof st);
}

std::string errno_text() { return std::strerror(errno); }

std::string mode_text(mode_t m) {
    char buf[8];
    std::snprintf(buf, sizeof buf, "%04o", static_cast<unsigned>(m & 07777));
    return buf;
}

// The one rule (docs/deploy.md): root:teleop 0640, root writes it, the service's group reads it.
// A key of one's own, mode 0600, also works (a development machine, the demo). Never writable by
// the group, never readable by others; root may check any key.
std::string key_mode_problem(const struct stat& st) {
    if ((st.st_mode & 007) != 0) return "mode " + mode_text(st.st_mode) + " lets others read it";
    if ((st.st_mode & 020) != 0) return "mode " + mode_text(st.st_mode) + " lets the group write it";
    if ((st.st_mode & 040) != 0 && st.st_uid != 0)
        return "mode " + mode_text(st.st_mode) + " lets the group read a key root does not own (uid " +
               std::to_string(st.st_uid) + ")";
    if (st.st_uid != 0 && st.st_uid != ::geteuid() && ::geteuid() != 0)
        return "owned by uid " + std::to_string(st.st_uid) + ", neither root nor this user (uid " +
               std::to_string(::geteuid()) + ")";
    return "";
}

}  // namespace

std::string key_fingerprint(const Key& key) {
    std::uint8_t h[8];
    crypto_generichash(h, sizeof h, key.data(), kKeySize, nullptr, 0);
    char hex[2 * sizeof h + 1];
    sodium_bin2hex(hex, sizeof hex, h, sizeof h);
    return hex;
}

Key::~Key() { sodium_memzero(bytes_.data(), bytes_.size()); }

bool crypto_ready(std::string* error) {
    if (sodium_init() < 0) {
        if (error) *error = "libsodium: sodium_init() failed (no entropy source?)";
        return false;
    }
    return true;
}

bool load_key_file(const std::string& path, Key* key, std::string* error) {
    if (!crypto_ready(error)) return false;
    // O_NONBLOCK: a FIFO here must not block start-up in open(); fstat below refuses it.
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
    if (fd < 0) {
        *error = "key file " + path + ": cannot open: " + errno_text() +
                 (errno == ELOOP ? " (symbolic links are refused; point at the file itself)"
                                 : " (create one with teleop-keygen " + path + ")");
        return false;
    }
    struct stat st {};
    bool ok = false;
    if (::fstat(fd, &st) != 0) {
        *error = "key file " + path + ": fstat failed: " + errno_text();
    } else if (!S_ISREG(st.st_mode)) {
        *error = "key file " + path + ": not a regular file";
    } else if (const std::string why = key_mode_problem(st); !why.empty()) {
        *error = "key file " + path + ": " + why + "; " + kKeyRule + ": chown root:teleop " + path + " && chmod 0640 " + path;
    } else if (st.st_size != static_cast<off_t>(kKeySize)) {
        *error = "key file " + path + ": " + std::to_string(st.st_size) + " bytes, must be exactly " +
                 std::to_string(kKeySize) + " raw bytes (generate with teleop-keygen)";
    } else {
        std::size_t got = 0;
        while (got < kKeySize) {
            const ssize_t n = ::read(fd, key->data() + got, kKeySize - got);
            if (n <= 0) break;
            got += static_cast<std::size_t>(n);
        }
        if (got != kKeySize) {
            *error = "key file " + path + ": short read: " + errno_text();
        } else if (sodium_is_zero(key->data(), kKeySize)) {
            // A placeholder (`truncate -s 32`, `head -c 32 /dev/zero`) is a key everyone knows.
            *error = "key file " + path + ": all " + std::to_string(kKeySize) +
                     " bytes are zero, which is no secret; make a key with teleop-keygen (it refuses to "
                     "overwrite: remove this file first)";
        } else {
            ok = true;
        }
    }
    ::close(fd);
    return ok;
}

bool write_key_file(const std::string& path, std::string* error) {
    if (!crypto_ready(error)) return false;
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0600);
    if (fd < 0) {
        *error = "key file " + path + ": cannot create: " + errno_text() +
                 (errno == EEXIST ? " (refusing to overwrite an existing key)" : "");
        return false;
    }
    Key k;
    randombytes_buf(k.data(), kKeySize);
    bool ok = ::fchmod(fd, 0600) == 0 && ::write(fd, k.data(), kKeySize) == static_cast<ssize_t>(kKeySize);
    if (ok) ok = ::fsync(fd) == 0;
    if (!ok) *error = "key file " + path + ": write failed: " + errno_text();
    ::close(fd);
    if (!ok) ::unlink(path.c_str());
    return ok;
}

Key derive_handshake_key(const Key& psk) noexcept {
    Key k;
    keyed_hash(k.data(), kKeySize, psk, "teleop-link/v1/handshake", nullptr, 0);
    return k;
}

void derive_session(const Key& psk, const Nonce& initiator, const Nonce& responder, Key* session_key,
                    std::uint64_t* session_id) noexcept {
    std::uint8_t both[2 * kNonceSize];
    std::memcpy(both, initiator.data(), kNonceSize);
    std::memcpy(both + kNonceSize, responder.data(), kNonceSize);
    keyed_hash(session_key->data(), kKeySize, psk, "teleop-link/v1/session-key", both, sizeof both);
    std::uint8_t id[16];
    keyed_hash(id, sizeof id, psk, "teleop-link/v1/session-id", both, sizeof both);
    std::uint64_t v = 0;
    for (int i = 7; i >= 0; --i) v = (v << 8) | id[i];
    *session_id = v == 0 ? 1 : v;  // 0 marks handshake packets
}

void sign(Bytes& packet, const Key& key) noexcept {
    static_assert(crypto_auth_BYTES == kTagSize && crypto_auth_KEYBYTES == kKeySize);
    crypto_auth(packet.data() + kSignedSize, packet.data(), kSignedSize, key.data());
}

bool verify(const std::uint8_t* packet, const Key& key) noexcept {
    return crypto_auth_verify(packet + kSignedSize, packet, kSignedSize, key.data()) == 0;
}

Mac::Mac() noexcept : Mac(Key{}) {}

Mac::Mac(const Key& key) noexcept {
    crypto_auth_hmacsha512256_init(&keyed_, key.data(), kKeySize);
}

Mac::~Mac() { wipe(); }

void Mac::wipe() noexcept { sodium_memzero(&keyed_, sizeof keyed_); }

void Mac::sign(Bytes& packet) const noexcept {
    crypto_auth_hmacsha512256_state s = keyed_;
    crypto_auth_hmacsha512256_update(&s, packet.data(), kSignedSize);
    crypto_auth_hmacsha512256_final(&s, packet.data() + kSignedSize);
    sodium_memzero(&s, sizeof s);
}

bool Mac::verify(const std::uint8_t* packet) const noexcept {
    crypto_auth_hmacsha512256_state s = keyed_;
    std::uint8_t tag[kTagSize];
    crypto_auth_hmacsha512256_update(&s, packet, kSignedSize);
    crypto_auth_hmacsha512256_final(&s, tag);
    sodium_memzero(&s, sizeof s);
    return crypto_verify_32(tag, packet + kSignedSize) == 0;  // constant time
}

NonceSource::NonceSource() {
    std::string ignored;
    crypto_ready(&ignored);
    randombytes_buf(secret_.data(), kKeySize);
}

NonceSource::NonceSource(std::uint64_t seed) noexcept {
    std::uint8_t s[8];
    for (int i = 0; i < 8; ++i) s[i] = static_cast<std::uint8_t>(seed >> (8 * i));
    keyed_hash(secret_.data(), kKeySize, Key{}, "teleop-link/v1/test-nonce-seed", s, sizeof s);
}

Nonce NonceSource::next() noexcept {
    std::uint8_t c[8];
    ++counter_;
    for (int i = 0; i < 8; ++i) c[i] = static_cast<std::uint8_t>(counter_ >> (8 * i));
    Nonce n;
    keyed_hash(n.data(), kNonceSize, secret_, "teleop-link/v1/nonce", c, sizeof c);
    return n;
}

}  // namespace teleop::link
