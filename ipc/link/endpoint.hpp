// One side of the link: handshake, authentication, replay window, supervision and the safety
// decision, over any Datagram. Called from the link step once per cycle:
//
//     const SafetyDecision& d = link.poll(now);   // drain the socket, judge this cycle
//     ... use link.command() / link.report() if d.follow (slave) or scale force by d.force_scale
//     link.send(now, my_command_or_report);        // data when up, hello while handshaking
//
// The master initiates the handshake (hello with a fresh nonce, repeated every hello_every cycles),
// the slave answers (hello-ack with its own nonce); both derive the session key and id from the
// two nonces, and the slave's session is confirmed by the first data packet under the new key.
// A lost link ends the session on both sides; only a new handshake starts another one.
#pragma once

#include <array>
#include <cstdint>

#include "ipc/link/auth.hpp"
#include "ipc/link/counters.hpp"
#include "ipc/link/datagram.hpp"
#include "ipc/link/replay.hpp"
#include "ipc/link/safety.hpp"
#include "ipc/link/supervision.hpp"
#include "ipc/link/wire.hpp"

namespace teleop::link {

struct EndpointConfig {
    Role role = Role::kMaster;
    PeerAddr peer;                          // the only source accepted
    std::uint32_t lost_after = 20;          // consecutive cycles without a fresh packet
    std::uint32_t replay_window = 64;       // sequence numbers (1..ReplayWindow::kMaxSize)
    std::uint32_t hello_every = 10;         // cycles between hellos while handshaking
    std::uint32_t max_recv_per_cycle = 64;  // bounds the work a flood can cause in one cycle
    rt::Nanos ramp_time = 100 * rt::kMillisecond;
};

class Endpoint {
public:
    Endpoint(const EndpointConfig& config, const Key& psk, Datagram& io, NonceSource nonces);

    const SafetyDecision& poll(rt::Nanos now) noexcept;
    void send(rt::Nanos now, const MasterCommand& command) noexcept;  // master
    void send(rt::Nanos now, const SlaveReport& report) noexcept;     // slave

    // The newest command/report of the current session and whether it arrived in the last poll.
    const MasterCommand& command() const noexcept { return peer_.command; }
    const SlaveReport& report() const noexcept { return peer_.report; }
    bool fresh() const noexcept { return fresh_this_cycle_; }
    std::uint64_t peer_seq() const noexcept { return replay_.highest(); }

    bool established() const noexcept { return session_id_ != 0 && confirmed_; }
    std::uint64_t epoch() const noexcept { return epoch_; }
    const SafetyDecision& decision() const noexcept { return decision_; }
    const Supervision& supervision() const noexcept { return supervision_; }
    const LinkCounters& counters() const noexcept { return counters_; }
    const EndpointConfig& config() const noexcept { return config_; }

private:
    void handle(const std::uint8_t* p, std::size_t len, const PeerAddr& from, rt::Nanos now) noexcept;
    void handle_hello(const Packet& pk, rt::Nanos now) noexcept;
    void handle_ack(const Packet& pk, rt::Nanos now) noexcept;
    void handle_data(const std::uint8_t* p, rt::Nanos now) noexcept;
    void drop(DropReason r, const PeerAddr& from) noexcept;
    void start_session(const Nonce& initiator, const Nonce& responder) noexcept;
    void end_session() noexcept;
    void send_ack(rt::Nanos now) noexcept;
    void send_data(rt::Nanos now) noexcept;
    void transmit() noexcept;
    void fill_header(Kind kind, std::uint64_t seq, rt::Nanos now) noexcept;

    EndpointConfig config_;
    Key psk_;
    Mac handshake_mac_, session_mac_;
    Datagram& io_;
    NonceSource nonces_;

    // Session.
    std::uint64_t session_id_ = 0, epoch_ = 0, tx_seq_ = 0, hello_seq_ = 0;
    bool confirmed_ = false;        // slave: data seen under the new key; master: ack received
    Nonce initiator_{}, responder_{};
    std::uint32_t hello_countdown_ = 0;
    std::array<Nonce, 8> seen_hellos_{};  // slave: recent initiator nonces, against hello replay
    std::size_t seen_next_ = 0;

    // What we echo back for the peer's round-trip measurement.
    std::uint64_t echo_seq_ = 0;
    rt::Nanos echo_time_ = 0, echo_arrival_ = 0;
    std::uint64_t last_rtt_echo_ = 0;
    // Hello being answered (slave) for the ack's echo.
    std::uint64_t hello_rx_seq_ = 0;
    rt::Nanos hello_rx_time_ = 0, hello_rx_arrival_ = 0;

    ReplayWindow replay_;
    Supervision supervision_;
    SafetyGate gate_;
    SafetyDecision decision_;
    LinkCounters counters_;
    Packet peer_;  // latest applied payloads
    Packet out_;
    Packet in_;
    Bytes tx_{}, rx_{};
    bool fresh_this_cycle_ = false;
};

}  // namespace teleop::link
