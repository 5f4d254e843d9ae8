// UDP backend of the datagram seam: one non-blocking IPv4 socket bound to the local address,
// sending to the configured peer, with a receive buffer sized for bursts. Until the first session
// is up it is not connect()ed, so datagrams from other sources reach the endpoint and are counted
// (wrong_peer: a misconfigured peer shows). Once the peer is proven the endpoint calls
// lock_to_peer() and the socket is connect()ed to it for good: the kernel then drops every
// datagram from another address before it takes room in the receive buffer, so a flood from a
// foreign address can neither crowd out the real packets nor cost the link thread anything.
// (It is never disconnected: after a bind to port 0 a disconnect would give up the port.)
#pragma once

#include <string>

#include "ipc/link/datagram.hpp"

namespace teleop::link {

class UdpDatagram final : public Datagram {
public:
    UdpDatagram() = default;
    ~UdpDatagram() override;
    UdpDatagram(const UdpDatagram&) = delete;
    UdpDatagram& operator=(const UdpDatagram&) = delete;

    // Start-up: socket, bind, optional SO_PRIORITY/DSCP for the control traffic.
    bool open(const PeerAddr& local, const PeerAddr& peer, std::string* error);
    PeerAddr local() const { return local_; }  // port filled in when bound to port 0
    int fd() const { return fd_; }

    IoStatus send(const std::uint8_t* data, std::size_t len) noexcept override;
    IoStatus recv(std::uint8_t* buf, std::size_t cap, std::size_t* len, PeerAddr* from) noexcept override;
    void lock_to_peer(const PeerAddr& peer) noexcept override;
    // CLOCK_REALTIME, the clock of the kernel's receive timestamps (SO_TIMESTAMPNS): a datagram's
    // arrival is when the kernel took it, however long it then waited for the loop's poll.
    rt::Nanos stamp(rt::Nanos loop_now) noexcept override;
    // Without a kernel timestamp: the clock at the receive, in the same clock as the sends.
    rt::Nanos arrival_stamp(rt::Nanos loop_now) noexcept override { return arrival_ > 0 ? arrival_ : stamp(loop_now); }
    bool locked() const noexcept { return locked_; }
    int receive_buffer() const noexcept { return rcvbuf_; }  // bytes, as the kernel granted
    void set_peer(const PeerAddr& peer) noexcept { peer_ = peer; }

private:
    int fd_ = -1;
    int rcvbuf_ = 0;
    bool locked_ = false;
    rt::Nanos arrival_ = 0;  // the last datagram's kernel receive time; 0: none given
    PeerAddr local_, peer_;
};

}  // namespace teleop::link
