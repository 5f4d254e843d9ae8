#include "ipc/link/endpoint.hpp"

#include <sodium.h>

#include <algorithm>

namespace teleop::link {
namespace {

Role peer_role(Role r) { return r == Role::kMaster ? Role::kSlave : Role::kMaster; }

bool same(const Nonce& a, const Nonce& b) { return sodium_memcmp(a.data(), b.data(), kNonceSize) == 0; }

}  // namespace

const char* to_string(DropReason r) noexcept {
    switch (r) {
    case DropReason::kWrongPeer: return "wrong_peer";
    case DropReason::kMalformed: return "malformed";
    case DropReason::kWrongVersion: return "wrong_version";
    case DropReason::kWrongRole: return "wrong_role";
    case DropReason::kNoSession: return "no_session";
    case DropReason::kUnauthenticated: return "unauthenticated";
    case DropReason::kReplayed: return "replayed";
    case DropReason::kStale: return "stale";
    case DropReason::kCount: break;
    }
    return "?";
}

Endpoint::Endpoint(const EndpointConfig& config, const Key& psk, Datagram& io, NonceSource nonces)
    : config_(config),
      psk_(psk),
      handshake_mac_(derive_handshake_key(psk)),
      io_(io),
      nonces_(nonces),
      replay_(config.replay_window),
      supervision_(config.lost_after),
      gate_(config.ramp_time) {
    if (config_.role == Role::kMaster) initiator_ = nonces_.next();
}

void Endpoint::drop(DropReason r, const PeerAddr& from) noexcept {
    const auto i = static_cast<std::size_t>(r);
    bump(counters_.dropped[i]);
    counters_.last_source[i].store((std::uint64_t{from.ip} << 16) | from.port, std::memory_order_relaxed);
}

const SafetyDecision& Endpoint::poll(rt::Nanos now) noexcept {
    fresh_this_cycle_ = false;
    for (std::uint32_t i = 0; i < config_.max_recv_per_cycle; ++i) {
        std::size_t len = 0;
        PeerAddr from;
        const IoStatus s = io_.recv(rx_.data(), rx_.size(), &len, &from);
        if (s == IoStatus::kEmpty) break;
        if (s == IoStatus::kError) {
            bump(counters_.recv_errors);
            break;
        }
        handle(rx_.data(), len, from, now);
    }
    if (established()) {
        supervision_.end_cycle(fresh_this_cycle_);
        if (supervision_.lost()) {
            bump(counters_.losses);
            end_session();
        }
    }
    decision_ = gate_.update(now, established(), supervision_.lost(), epoch_);
    return decision_;
}

void Endpoint::handle(const std::uint8_t* p, std::size_t len, const PeerAddr& from, rt::Nanos now) noexcept {
    if (!(from == config_.peer)) return drop(DropReason::kWrongPeer, from);
    switch (check_header(p, len)) {
    case DecodeStatus::kOk: break;
    case DecodeStatus::kMalformed: return drop(DropReason::kMalformed, from);
    case DecodeStatus::kWrongVersion: return drop(DropReason::kWrongVersion, from);
    }
    if (peek_role(p) != peer_role(config_.role)) return drop(DropReason::kWrongRole, from);
    const Kind kind = peek_kind(p);
    if (kind == Kind::kData) {
        if (session_id_ == 0 || peek_session(p) != session_id_) return drop(DropReason::kNoSession, from);
        if (!session_mac_.verify(p)) return drop(DropReason::kUnauthenticated, from);
        const ReplayVerdict v = replay_.check(peek_seq(p));
        if (v == ReplayVerdict::kReplayed) return drop(DropReason::kReplayed, from);
        if (v == ReplayVerdict::kStale) return drop(DropReason::kStale, from);
        if (decode(p, len, &in_) != DecodeStatus::kOk) return drop(DropReason::kMalformed, from);
        return handle_data(p, now);
    }
    // Handshakes go one way each: hello master -> slave, ack slave -> master.
    const bool expected = (kind == Kind::kHello) == (config_.role == Role::kSlave);
    if (!expected) return drop(DropReason::kWrongRole, from);
    if (!handshake_mac_.verify(p)) return drop(DropReason::kUnauthenticated, from);
    if (decode(p, len, &in_) != DecodeStatus::kOk) return drop(DropReason::kMalformed, from);
    if (kind == Kind::kHello) handle_hello(in_, now);
    else handle_ack(in_, now);
}

void Endpoint::handle_data(const std::uint8_t*, rt::Nanos now) noexcept {
    const std::uint64_t seq = in_.header.seq;
    const std::uint64_t highest = replay_.highest();
    const ReplayVerdict v = replay_.accept(seq);
    if (v == ReplayVerdict::kReordered) {
        // Authentic and new, but something newer was already applied: never apply it.
        supervision_.on_late_fill();
        bump(counters_.late);
        return;
    }
    if (highest != 0 && seq > highest + 1) supervision_.on_sequence_gap(seq - highest - 1);
    if (!confirmed_) {  // slave: the first data packet under the new key completes the handshake
        confirmed_ = true;
        ++epoch_;
        bump(counters_.sessions);
    }
    if (in_.header.echo_seq != 0 && in_.header.echo_seq > last_rtt_echo_ && in_.header.echo_seq <= tx_seq_) {
        last_rtt_echo_ = in_.header.echo_seq;
        const rt::Nanos rtt = now - in_.header.echo_time - in_.header.echo_hold;
        if (rtt >= 0) supervision_.on_rtt(rtt);
    }
    echo_seq_ = seq;
    echo_time_ = in_.header.send_time;
    echo_arrival_ = now;
    if (config_.role == Role::kSlave) peer_.command = in_.command;
    else peer_.report = in_.report;
    fresh_this_cycle_ = true;
    bump(counters_.fresh);
}

void Endpoint::handle_hello(const Packet& pk, rt::Nanos now) noexcept {
    const Nonce& n = pk.hello.initiator;
    if (session_id_ != 0 && same(n, initiator_)) {
        if (confirmed_) return drop(DropReason::kReplayed, config_.peer);
        // Our ack was lost or is still on its way: answer again with the same nonces.
        hello_rx_seq_ = pk.header.seq;
        hello_rx_time_ = pk.header.send_time;
        hello_rx_arrival_ = now;
        return send_ack(now);
    }
    for (const Nonce& s : seen_hellos_)
        if (same(s, n)) return drop(DropReason::kReplayed, config_.peer);
    seen_hellos_[seen_next_] = n;
    seen_next_ = (seen_next_ + 1) % seen_hellos_.size();
    // A new hello means the master started over: whatever session we had is finished.
    end_session();
    const Nonce mine = nonces_.next();
    start_session(n, mine);
    hello_rx_seq_ = pk.header.seq;
    hello_rx_time_ = pk.header.send_time;
    hello_rx_arrival_ = now;
    send_ack(now);
}

void Endpoint::handle_ack(const Packet& pk, rt::Nanos now) noexcept {
    if (session_id_ != 0 || !same(pk.ack.initiator, initiator_))
        return drop(DropReason::kStale, config_.peer);
    start_session(pk.ack.initiator, pk.ack.responder);
    confirmed_ = true;
    ++epoch_;
    bump(counters_.sessions);
    const rt::Nanos rtt = now - pk.header.echo_time - pk.header.echo_hold;
    if (pk.header.echo_seq == hello_seq_ && rtt >= 0) supervision_.on_rtt(rtt);
}

void Endpoint::start_session(const Nonce& initiator, const Nonce& responder) noexcept {
    initiator_ = initiator;
    responder_ = responder;
    Key session_key;
    derive_session(psk_, initiator, responder, &session_key, &session_id_);
    session_mac_ = Mac(session_key);
    confirmed_ = false;
    tx_seq_ = 0;
    echo_seq_ = 0;
    last_rtt_echo_ = 0;
    replay_.reset();
    supervision_.reset();
}

void Endpoint::end_session() noexcept {
    session_mac_.wipe();
    session_id_ = 0;
    confirmed_ = false;
    if (config_.role == Role::kMaster) {
        initiator_ = nonces_.next();  // a fresh handshake, never the old one again
        hello_countdown_ = 0;
    }
}

void Endpoint::fill_header(Kind kind, std::uint64_t seq, rt::Nanos now) noexcept {
    Header& h = out_.header;
    h = Header{};
    h.kind = kind;
    h.role = config_.role;
    h.seq = seq;
    h.send_time = now;
}

void Endpoint::transmit() noexcept {
    encode(out_, tx_);
    (out_.header.kind == Kind::kData ? session_mac_ : handshake_mac_).sign(tx_);
    if (io_.send(tx_.data(), tx_.size()) == IoStatus::kOk) bump(counters_.sent);
    else bump(counters_.send_failed);
}

void Endpoint::send_ack(rt::Nanos now) noexcept {
    fill_header(Kind::kHelloAck, 1, now);
    out_.header.echo_seq = hello_rx_seq_;
    out_.header.echo_time = hello_rx_time_;
    out_.header.echo_hold = std::max<rt::Nanos>(now - hello_rx_arrival_, 0);
    out_.ack.initiator = initiator_;
    out_.ack.responder = responder_;
    transmit();
    bump(counters_.acks_sent);
}

void Endpoint::send_data(rt::Nanos now) noexcept {
    fill_header(Kind::kData, ++tx_seq_, now);
    out_.header.session = session_id_;
    if (echo_seq_ != 0) {
        out_.header.echo_seq = echo_seq_;
        out_.header.echo_time = echo_time_;
        out_.header.echo_hold = std::max<rt::Nanos>(now - echo_arrival_, 0);
    }
    transmit();
}

void Endpoint::send(rt::Nanos now, const MasterCommand& command) noexcept {
    if (config_.role != Role::kMaster) return;
    if (established()) {
        out_.command = command;
        return send_data(now);
    }
    if (hello_countdown_ > 0) {
        --hello_countdown_;
        return;
    }
    hello_countdown_ = config_.hello_every > 0 ? config_.hello_every - 1 : 0;
    fill_header(Kind::kHello, ++hello_seq_, now);
    out_.hello.initiator = initiator_;
    transmit();
    bump(counters_.hellos_sent);
}

void Endpoint::send(rt::Nanos now, const SlaveReport& report) noexcept {
    if (config_.role != Role::kSlave || !established()) return;
    out_.report = report;
    send_data(now);
}

}  // namespace teleop::link
