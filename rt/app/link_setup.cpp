#include "rt/app/link_setup.hpp"

namespace teleop::app {

bool make_link(const config::TeleopConfig& cfg, link::Datagram* datagram, std::uint64_t nonce_seed,
               LinkParts* out, std::string* error) {
    if (!link::crypto_ready(error)) return false;
    link::Key psk;
    if (!link::load_key_file(cfg.link.key_file, &psk, error)) return false;

    link::EndpointConfig ec;
    ec.role = cfg.role == config::Role::kMaster ? link::Role::kMaster : link::Role::kSlave;
    if (!link::parse_ipv4(cfg.link.peer, cfg.link.peer_port, &ec.peer, error)) {
        *error = "link.peer: " + *error;
        return false;
    }
    ec.lost_after = cfg.link.lost_after;
    // lost_after counts the box's loop periods (docs/config.md): the loss window is lost_after x
    // rt.period_us, 20 ms at 1 kHz, 200 ms at the rt tier's 100 Hz (not 20 ms: two of its ticks)
    ec.period = static_cast<rt::Nanos>(cfg.rt.period_us) * rt::kMicrosecond;
    ec.replay_window = cfg.link.replay_window;
    ec.hello_every = cfg.link.hello_every;
    ec.ramp_time = rt::from_seconds(cfg.link.force_ramp_s);

    if (datagram == nullptr) {
        link::PeerAddr local;
        if (!link::parse_ipv4(cfg.link.bind, cfg.link.bind_port, &local, error)) {
            *error = "link.bind: " + *error;
            return false;
        }
        out->udp = std::make_unique<link::UdpDatagram>();
        if (!out->udp->open(local, ec.peer, error)) return false;
        datagram = out->udp.get();
    }
    link::NonceSource nonces = nonce_seed != 0 ? link::NonceSource(nonce_seed) : link::NonceSource();
    out->endpoint = std::make_unique<link::Endpoint>(ec, psk, *datagram, nonces);
    return true;
}

}  // namespace teleop::app
