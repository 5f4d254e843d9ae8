#include "ipc/link/endpoint.hpp"

#include <algorithm>

namespace teleop::link {
namespace {

Role peer_role(Role r) { return r == Role::kMaster ? Role::kSlave : Role::kMaster; }

// How far ahead of the newest applied seq a data packet may claim to be. The peer sends one packet
// per cycle, and more than lost_after cycles without one ends the session, so an authentic packet
// is never much further ahead; anything beyond is junk and costs no tag check.
std::uint64_t max_ahead(const EndpointConfig& c) {
    return std::max<std::uint64_t>(64, 4 * std::uint64_t{c.lost_after});
}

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
      window_(static_cast<rt::Nanos>(std::max(config.lost_after, 1u)) * std::max<rt::Nanos>(config.period, 1)),
      replay_(config.replay_window),
      supervision_(config.lost_after),
      gate_(config.ramp_time) {
    if (config_.role == Role::kMaster) initiator_ = nonces_.next();
    counters_.peer.store((std::uint64_t{config_.peer.ip} << 16) | config_.peer.port, std::memory_order_relaxed);
}

void Endpoint::drop(DropReason r, const PeerAddr& from) noexcept {
    const auto i = static_cast<std::size_t>(r);
    bump(counters_.dropped[i]);
    counters_.last_source[i].store((std::uint64_t{from.ip} << 16) | from.port, std::memory_order_relaxed);
}

void Endpoint::lose(LossCause cause) noexcept {
    bump(counters_.losses);
    if (cause == LossCause::kGap) bump(counters_.losses_gap);
    end_session();
}

const SafetyDecision& Endpoint::poll(rt::Nanos now) noexcept {
    fresh_this_cycle_ = false;
    // Judged by elapsed time first: if this poll comes more than a loss window after the previous
    // one, this box was frozen (SIGSTOP, a stall): whatever waits in the socket is stale, and the
    // session is over before any of it is looked at.
    if (established() && polled_ && now - last_poll_ > window_) lose(LossCause::kGap);
    polled_ = true;
    last_poll_ = now;
    for (std::uint32_t i = 0; i < config_.max_recv_per_cycle; ++i) {
        std::size_t len = 0;
        PeerAddr from;
        const IoStatus s = io_.recv(rx_.data(), rx_.size(), &len, &from);
        if (s == IoStatus::kEmpty) break;
        if (s == IoStatus::kError) {
            bump(counters_.recv_errors);
            break;
        }
        rx_stamp_ = io_.arrival_stamp(now);
        handle(rx_.data(), len, from, now);
    }
    // Before the session's first data could have come back (Endpoint::first_by_), a cycle without
    // it is not a miss: counting them lost every session whose round trip exceeds the loss window,
    // though a constant delay leaves a fresh packet in every cycle after the first round trip.
    if (established() && (have_fresh_ || now >= first_by_)) {
        supervision_.end_cycle(fresh_this_cycle_);
        if (supervision_.lost() || now - last_fresh_ > window_) lose(LossCause::kTimeout);
    }
    if (established() && !locked_) {
        // The peer is proven: from now on the socket takes only its datagrams, so a flood from any
        // other address is dropped by the kernel and never competes with the real packets.
        io_.lock_to_peer(config_.peer);
        locked_ = true;
    }
    const LinkState before = gate_.state();
    decision_ = gate_.update(now, established(), supervision_.lost(), epoch_);
    if (before == LinkState::kUp && decision_.state != LinkState::kUp) bump(counters_.safe_entered);
    if (before != LinkState::kUp && decision_.state == LinkState::kUp) bump(counters_.safe_left);
    decision_.peer_age = established() && have_fresh_ ? now - last_fresh_ : -1;
    decision_.peer_current = decision_.peer_age >= 0 && decision_.peer_age <= window_;
    return decision_;
}

// Data checks that need no key, before the tag: our session or a pending one, and a sequence
// number inside the window. Sets the key to verify with, and the pending handshake it would prove.
bool Endpoint::prefilter_data(const std::uint8_t* p, const PeerAddr& from, const Mac** mac, Pending** proof) noexcept {
    const std::uint64_t id = peek_session(p), seq = peek_seq(p);
    if (established() && id == session_id_) {
        const ReplayVerdict v = replay_.check(seq);
        if (v == ReplayVerdict::kReplayed) return drop(DropReason::kReplayed, from), false;
        const bool too_far = v == ReplayVerdict::kFresh && seq - replay_.highest() > max_ahead(config_);
        if (v == ReplayVerdict::kStale || too_far) return drop(DropReason::kStale, from), false;
        *mac = &session_mac_;
        return true;
    }
    if (config_.role == Role::kSlave && id != 0)
        for (Pending& pd : pending_)
            if (pd.used && pd.session_id == id) {
                if (seq == 0 || seq > max_ahead(config_)) return drop(DropReason::kStale, from), false;
                *mac = &pd.mac;
                *proof = &pd;
                return true;
            }
    return drop(DropReason::kNoSession, from), false;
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
        const Mac* mac = nullptr;
        Pending* proof = nullptr;
        if (!prefilter_data(p, from, &mac, &proof)) return;
        bump(counters_.mac_checks);
        if (!mac->verify(p)) return drop(DropReason::kUnauthenticated, from);
        if (decode(p, len, &in_) != DecodeStatus::kOk) return drop(DropReason::kMalformed, from);
        if (proof != nullptr) promote(*proof, now);  // authentic data under a pending key: proven fresh
        return handle_data(now);
    }
    // Handshakes go one way each: hello master -> slave, ack slave -> master.
    const bool expected = (kind == Kind::kHello) == (config_.role == Role::kSlave);
    if (!expected) return drop(DropReason::kWrongRole, from);
    bump(counters_.mac_checks);
    if (!handshake_mac_.verify(p)) return drop(DropReason::kUnauthenticated, from);
    if (decode(p, len, &in_) != DecodeStatus::kOk) return drop(DropReason::kMalformed, from);
    if (kind == Kind::kHello) handle_hello(in_, now);
    else handle_ack(in_, now);
}

void Endpoint::handle_data(rt::Nanos now) noexcept {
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
    if (in_.header.echo_seq != 0 && in_.header.echo_seq > last_rtt_echo_ && in_.header.echo_seq <= tx_seq_) {
        last_rtt_echo_ = in_.header.echo_seq;
        // NTP's four times: T1 our send (echoed), T2 = T3 - hold its arrival there, T3 its send
        // (this packet's), T4 this arrival; the network's round trip and the peer clock's offset
        const rt::Nanos t1 = in_.header.echo_time, t3 = in_.header.send_time, t4 = rx_stamp_;
        const rt::Nanos rtt = t4 - t1 - in_.header.echo_hold;
        if (rtt >= 0) {
            supervision_.on_rtt(rtt);
            peer_offset_ = ((t3 - in_.header.echo_hold - t1) + (t3 - t4)) / 2;
        }
    }
    echo_seq_ = seq;
    echo_time_ = in_.header.send_time;
    echo_arrival_ = rx_stamp_;
    if (config_.role == Role::kSlave) peer_.command = in_.command;
    else peer_.report = in_.report;
    fresh_this_cycle_ = true;
    last_fresh_ = now;
    have_fresh_ = true;
    bump(counters_.fresh);
}

void Endpoint::fill_header(Kind kind, std::uint64_t seq, rt::Nanos now) noexcept {
    Header& h = out_.header;
    h = Header{};
    h.kind = kind;
    h.role = config_.role;
    h.seq = seq;
    h.send_time = io_.stamp(now);  // just before the send (transmit), in the backend's clock
}

void Endpoint::transmit() noexcept {
    encode(out_, tx_);
    (out_.header.kind == Kind::kData ? session_mac_ : handshake_mac_).sign(tx_);
    if (io_.send(tx_.data(), tx_.size()) == IoStatus::kOk) bump(counters_.sent);
    else bump(counters_.send_failed);
}

void Endpoint::send_data(rt::Nanos now) noexcept {
    fill_header(Kind::kData, ++tx_seq_, now);
    out_.header.session = session_id_;
    if (echo_seq_ != 0) {
        out_.header.echo_seq = echo_seq_;
        out_.header.echo_time = echo_time_;
        out_.header.echo_hold = std::max<rt::Nanos>(out_.header.send_time - echo_arrival_, 0);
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
