// One side of the link: handshake, authentication, replay window, supervision and the safety
// decision, over any Datagram. Called from the link step once per cycle:
//
//     const SafetyDecision& d = link.poll(now);   // drain the socket, judge this cycle
//     ... use link.command() / link.report() if d.follow (slave) or scale force by d.force_scale,
//     ... and render force only while d.peer_current (master)
//     link.send(now, my_command_or_report);        // data when up, hello while handshaking
//
// The master initiates the handshake (hello with a fresh nonce, repeated every hello_every cycles),
// the slave answers (hello-ack with its own fresh nonce, the challenge); both derive the session
// key and id from the two nonces. A hello proves nothing (it may be a replay), so the slave only
// keeps the answered handshake as *pending*: the first data packet under the new key proves that
// the sender holds the key and saw this very challenge, and only that ends a running session and
// starts the new one. A live session therefore ends only by the loss rule (time or cycles) or by a
// handshake proven fresh; replayed hellos and acks never disturb it.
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
    rt::Nanos period = rt::kMillisecond;    // the loop's period: loss window = lost_after x period
    std::uint32_t replay_window = 64;       // sequence numbers (1..ReplayWindow::kMaxSize)
    std::uint32_t hello_every = 10;         // cycles between hellos while handshaking
    std::uint32_t max_recv_per_cycle = 64;  // bounds the work a flood can cause in one cycle
    rt::Nanos ramp_time = 100 * rt::kMillisecond;
};

class Endpoint {
public:
    Endpoint(const EndpointConfig& config, const Key& psk, Datagram& io, NonceSource nonces);

    // At most this many answered hellos wait for their proof at once (slave).
    static constexpr std::size_t kPendingHandshakes = 4;

    const SafetyDecision& poll(rt::Nanos now) noexcept;
    void send(rt::Nanos now, const MasterCommand& command) noexcept;  // master
    void send(rt::Nanos now, const SlaveReport& report) noexcept;     // slave

    // The newest command/report of the current session and whether it arrived in the last poll.
    const MasterCommand& command() const noexcept { return peer_.command; }
    const SlaveReport& report() const noexcept { return peer_.report; }
    bool fresh() const noexcept { return fresh_this_cycle_; }
    // Age of the newest applied command/report of this session at the last poll (-1: none yet).
    rt::Nanos peer_age() const noexcept { return decision_.peer_age; }
    rt::Nanos loss_window() const noexcept { return window_; }
    std::uint64_t peer_seq() const noexcept { return replay_.highest(); }
    // The seq of the newest data packet we sent in this session (0: none): the peer's peer_seq()
    // numbers the same packet.
    std::uint64_t sent_seq() const noexcept { return tx_seq_; }

    bool established() const noexcept { return session_id_ != 0 && confirmed_; }
    std::uint64_t epoch() const noexcept { return epoch_; }
    std::uint64_t session_id() const noexcept { return established() ? session_id_ : 0; }  // on the wire anyway
    const SafetyDecision& decision() const noexcept { return decision_; }
    const Supervision& supervision() const noexcept { return supervision_; }
    // The peer's clock minus ours [ns], NTP style from the last round trip (symmetric paths assumed:
    // each one-way delay is the round trip's half); 0 before one.
    rt::Nanos peer_clock_offset() const noexcept { return peer_offset_; }
    const LinkCounters& counters() const noexcept { return counters_; }
    const EndpointConfig& config() const noexcept { return config_; }

private:
    struct Pending {  // slave: a hello answered, waiting for data under its key as proof
        bool used = false;
        Nonce initiator{}, responder{};
        std::uint64_t session_id = 0;
        Mac mac;
        std::uint64_t hello_seq = 0;  // the hello being answered, for the ack's echo
        rt::Nanos hello_time = 0, hello_arrival = 0;
    };

    void handle(const std::uint8_t* p, std::size_t len, const PeerAddr& from, rt::Nanos now) noexcept;
    bool prefilter_data(const std::uint8_t* p, const PeerAddr& from, const Mac** mac, Pending** proof) noexcept;
    void handle_hello(const Packet& pk, rt::Nanos now) noexcept;
    void handle_ack(const Packet& pk, rt::Nanos now) noexcept;
    void handle_data(rt::Nanos now) noexcept;
    void drop(DropReason r, const PeerAddr& from) noexcept;
    void start_session(const Nonce& initiator, const Nonce& responder, rt::Nanos now) noexcept;
    void promote(Pending& p, rt::Nanos now) noexcept;
    // timeout: nothing fresh from the peer within the window; gap: we did not poll within it.
    enum class LossCause : std::uint8_t { kTimeout, kGap };
    void lose(LossCause cause) noexcept;
    void end_session() noexcept;
    void send_ack(rt::Nanos now, const Pending& p) noexcept;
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
    std::array<Pending, kPendingHandshakes> pending_{};
    std::size_t pending_next_ = 0;
    bool locked_ = false;  // the datagram was told to take only the peer's packets

    // Supervision by elapsed time: the loss window, the last poll, the last fresh data packet.
    rt::Nanos window_;
    rt::Nanos last_poll_ = 0, last_fresh_ = 0;
    bool polled_ = false, have_fresh_ = false;
    // A session's first data cannot arrive before this: for the master, the handshake's round trip
    // (and one period, the slave's wait for its tick) after the ack; cycles before it are no misses.
    rt::Nanos first_by_ = 0;

    // What we echo back for the peer's round-trip measurement.
    std::uint64_t echo_seq_ = 0;
    rt::Nanos echo_time_ = 0, echo_arrival_ = 0;  // the peer's send time; its arrival (our stamp)
    std::uint64_t last_rtt_echo_ = 0;
    rt::Nanos rx_stamp_ = 0;    // the arrival stamp of the datagram being handled (Datagram::arrival_stamp)
    rt::Nanos peer_offset_ = 0;  // the peer's clock minus ours, from the last round trip (NTP's theta)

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
