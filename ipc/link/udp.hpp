// UDP backend of the datagram seam: one non-blocking IPv4 socket bound to the local address,
// sending to the configured peer. It is deliberately not connect()ed: a connected socket would
// drop datagrams from other sources inside the kernel, unseen, and the link must count and report
// them (wrong_peer). The endpoint filters on the source address instead.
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
    void set_peer(const PeerAddr& peer) noexcept { peer_ = peer; }

private:
    int fd_ = -1;
    PeerAddr local_, peer_;
};

}  // namespace teleop::link
