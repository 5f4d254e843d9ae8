// Packet authentication. The pre-shared key (32 bytes in a key file of mode 0600) never signs a
// packet itself: it keys BLAKE2b to derive a handshake key and, per session, a session key from
// both sides' nonces. Tags are HMAC-SHA-512-256 (libsodium crypto_auth) over bytes 0..135.
//
// Why HMAC and not Poly1305 (crypto_onetimeauth or an AEAD with empty plaintext): Poly1305 is a
// one-time authenticator, safe only if no key/nonce pair is ever reused. A pre-shared key lives
// across process restarts and sequence numbers restart with every session, so one slip in nonce
// bookkeeping would let an observer forge packets. HMAC has no nonce to get wrong, and at 168
// bytes it costs about a microsecond, well inside the 1 ms cycle (bench-link measures it).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <sodium.h>

#include "ipc/link/wire.hpp"

namespace teleop::link {

inline constexpr std::size_t kKeySize = 32;

// Key material; wiped when destroyed.
class Key {
public:
    Key() = default;
    explicit Key(const std::array<std::uint8_t, kKeySize>& bytes) : bytes_(bytes) {}
    Key(const Key&) = default;
    Key& operator=(const Key&) = default;
    ~Key();
    const std::uint8_t* data() const { return bytes_.data(); }
    std::uint8_t* data() { return bytes_.data(); }

private:
    std::array<std::uint8_t, kKeySize> bytes_{};
};

// Calls sodium_init once; false (with *error set) if libsodium cannot start.
bool crypto_ready(std::string* error);

// The key file rule, stated once (docs/deploy.md quotes it).
inline constexpr const char* kKeyRule = "the key is root:teleop, mode 0640 (or the user's own, mode 0600)";

// Reads a key file: a regular file, exactly 32 bytes, not all zero, never readable by others nor
// writable by the group, group-readable only when root owns it (kKeyRule), owned by root or the
// current user. Every failure says what is wrong and how to fix it.
bool load_key_file(const std::string& path, Key* key, std::string* error);

// A short name for a key that reveals nothing of it: the first 8 bytes of its BLAKE2b hash
// (crypto_generichash), in hex. teleop-keygen --check and teleopd's start-up line print it, so
// the two boxes can be compared.
std::string key_fingerprint(const Key& key);

// Writes 32 random bytes to a new file with mode 0600 (refuses to overwrite).
bool write_key_file(const std::string& path, std::string* error);

Key derive_handshake_key(const Key& psk) noexcept;
// Session key and a non-zero session id, both bound to the two nonces.
void derive_session(const Key& psk, const Nonce& initiator, const Nonce& responder, Key* session_key,
                    std::uint64_t* session_id) noexcept;

void sign(Bytes& packet, const Key& key) noexcept;
bool verify(const std::uint8_t* packet, const Key& key) noexcept;  // packet has kPacketSize bytes

// The same HMAC-SHA-512-256 with the key's inner and outer hash states computed once: every tag
// then costs 3 SHA-512 blocks instead of 5 (bench-link: 1.5 µs instead of 2.6 µs on the CI box).
// Tags are identical to sign()/verify() (test_link_auth checks it).
class Mac {
public:
    Mac() noexcept;
    explicit Mac(const Key& key) noexcept;
    Mac(const Mac&) noexcept = default;
    Mac& operator=(const Mac&) noexcept = default;
    ~Mac();
    void sign(Bytes& packet) const noexcept;
    bool verify(const std::uint8_t* packet) const noexcept;
    void wipe() noexcept;

private:
    crypto_auth_hmacsha512256_state keyed_;
};

// Nonces without a system call on the hot path: BLAKE2b keyed by a secret drawn once at start-up,
// over a counter.
class NonceSource {
public:
    NonceSource();                                  // secret from the system RNG
    explicit NonceSource(std::uint64_t seed) noexcept;  // deterministic, for lockstep tests
    Nonce next() noexcept;

private:
    Key secret_;
    std::uint64_t counter_ = 0;
};

}  // namespace teleop::link
