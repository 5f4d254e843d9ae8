// The datagram seam: the endpoint sends and receives whole datagrams through this interface, backed
// by a UDP socket on the rig and by an in-memory faulty link in lockstep tests. Both are
// non-blocking: recv() returns kEmpty when nothing is pending.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "rt/time.hpp"

namespace teleop::link {

// IPv4 address and port in host byte order.
struct PeerAddr {
    std::uint32_t ip = 0;
    std::uint16_t port = 0;
    friend bool operator==(const PeerAddr&, const PeerAddr&) = default;
};

std::string to_string(const PeerAddr& a);
// "A.B.C.D" and a port; false with *error naming what is wrong.
bool parse_ipv4(const std::string& text, std::uint16_t port, PeerAddr* out, std::string* error);

enum class IoStatus : std::uint8_t { kOk, kEmpty, kError };

class Datagram {
public:
    virtual ~Datagram() = default;
    virtual IoStatus send(const std::uint8_t* data, std::size_t len) noexcept = 0;
    // Receives one datagram (truncated to cap; *len is its full length so oversize shows).
    virtual IoStatus recv(std::uint8_t* buf, std::size_t cap, std::size_t* len,
                          PeerAddr* from) noexcept = 0;
    // Once the peer is proven (a session is up), the endpoint asks the backend to take datagrams
    // from that address only, if it can do so more cheaply than the endpoint's own source check
    // (a UDP socket connect()s). Default: nothing; the endpoint checks the source of each anyway.
    virtual void lock_to_peer(const PeerAddr&) noexcept {}
    // The link's timestamps (issue 16 §2: send times, echoes and hold times, docs/protocol.md),
    // in the backend's own clock. stamp(): now, read just before a send. arrival_stamp(): when
    // the datagram the last recv() returned arrived (a UDP socket's kernel receive time), not when
    // the loop polled it. Default: the loop's time passed in (a backend without a clock of its
    // own; the round trip then counts loop cycles).
    virtual rt::Nanos stamp(rt::Nanos loop_now) noexcept { return loop_now; }
    virtual rt::Nanos arrival_stamp(rt::Nanos loop_now) noexcept { return loop_now; }
};

}  // namespace teleop::link
