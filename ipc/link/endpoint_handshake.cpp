// The handshake half of the endpoint: hello (master -> slave), hello-ack (slave -> master), and
// the session's start, proof and end. See endpoint.hpp for why a hello alone changes nothing.
#include <sodium.h>

#include <algorithm>

#include "ipc/link/endpoint.hpp"

namespace teleop::link {
namespace {

bool same(const Nonce& a, const Nonce& b) { return sodium_memcmp(a.data(), b.data(), kNonceSize) == 0; }

// The longest handshake round trip the master waits for its first report on (a link this slow
// cannot be teleoperated; a longer figure is a wrong stamp).
constexpr rt::Nanos kMaxFirstDataWait = rt::kSecond;

}  // namespace

void Endpoint::handle_hello(const Packet& pk, rt::Nanos now) noexcept {
    const Nonce& n = pk.hello.initiator;
    if (established() && same(n, initiator_)) return drop(DropReason::kReplayed, config_.peer);
    Pending* slot = nullptr;
    for (Pending& p : pending_)
        if (p.used && same(p.initiator, n)) slot = &p;  // a repeat: our ack was lost, answer alike
    if (slot == nullptr) {
        // Possibly a replay; it costs a derivation and an ack, and changes nothing until data under
        // the key derived from our fresh challenge proves the sender (Endpoint::promote).
        slot = &pending_[pending_next_];
        pending_next_ = (pending_next_ + 1) % pending_.size();
        slot->used = true;
        slot->initiator = n;
        slot->responder = nonces_.next();
        Key key;
        derive_session(psk_, slot->initiator, slot->responder, &key, &slot->session_id);
        slot->mac = Mac(key);
        bump(counters_.hellos_answered);
    }
    slot->hello_seq = pk.header.seq;
    slot->hello_time = pk.header.send_time;
    slot->hello_arrival = rx_stamp_;
    send_ack(now, *slot);
}

void Endpoint::handle_ack(const Packet& pk, rt::Nanos now) noexcept {
    // Our nonce is new for every attempt, so an ack that echoes it answers this very attempt.
    if (session_id_ != 0 || !same(pk.ack.initiator, initiator_))
        return drop(DropReason::kStale, config_.peer);
    start_session(pk.ack.initiator, pk.ack.responder, now);
    Key key;
    derive_session(psk_, initiator_, responder_, &key, &session_id_);
    session_mac_ = Mac(key);
    confirmed_ = true;
    ++epoch_;
    bump(counters_.sessions);
    const rt::Nanos rtt = rx_stamp_ - pk.header.echo_time - pk.header.echo_hold;
    if (pk.header.echo_seq == hello_seq_ && rtt >= 0) supervision_.on_rtt(rtt);
    if (rtt >= 0) {
        // Our first data reaches the slave and its first report comes back a round trip from now
        // (plus the slave's wait for its tick): the loss window starts then. Any hello of this
        // attempt measures it (a round trip over hello_every cycles is answered to an older one).
        // Bounded, so a wrong stamp (a wall clock step) cannot hold a silent session open long.
        first_by_ = now + std::min(rtt, kMaxFirstDataWait) + std::max<rt::Nanos>(config_.period, 1);
        last_fresh_ = first_by_;
    }
}

void Endpoint::promote(Pending& p, rt::Nanos now) noexcept {
    if (established()) {  // the master started over, and has proven it: the old session is done
        bump(counters_.replaced);
        end_session();
    }
    start_session(p.initiator, p.responder, now);
    session_id_ = p.session_id;
    session_mac_ = p.mac;
    confirmed_ = true;
    ++epoch_;
    bump(counters_.sessions);
    for (Pending& q : pending_) {
        q.used = false;
        q.mac.wipe();
    }
}

void Endpoint::start_session(const Nonce& initiator, const Nonce& responder, rt::Nanos now) noexcept {
    initiator_ = initiator;
    responder_ = responder;
    confirmed_ = false;
    tx_seq_ = 0;
    echo_seq_ = 0;
    last_rtt_echo_ = 0;
    replay_.reset();
    supervision_.reset();
    last_fresh_ = now;  // the loss window runs from the session's start until the first packet
    first_by_ = now;    // (the master moves both to a round trip later: handle_ack)
    have_fresh_ = false;
}

void Endpoint::end_session() noexcept {
    session_mac_.wipe();
    session_id_ = 0;
    confirmed_ = false;
    have_fresh_ = false;
    if (config_.role == Role::kMaster) {
        initiator_ = nonces_.next();  // a fresh handshake, never the old one again
        hello_countdown_ = 0;
    }
}

void Endpoint::send_ack(rt::Nanos now, const Pending& p) noexcept {
    fill_header(Kind::kHelloAck, 1, now);
    out_.header.echo_seq = p.hello_seq;
    out_.header.echo_time = p.hello_time;
    out_.header.echo_hold = std::max<rt::Nanos>(out_.header.send_time - p.hello_arrival, 0);
    out_.ack.initiator = p.initiator;
    out_.ack.responder = p.responder;
    transmit();
    bump(counters_.acks_sent);
}

}  // namespace teleop::link
