#include "ipc/link/udp.hpp"

#include <arpa/inet.h>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <netinet/in.h>
#include <netinet/ip.h>
#include <sys/socket.h>
#include <ctime>
#include <unistd.h>

namespace teleop::link {
namespace {

constexpr int kReceiveBuffer = 1 << 20;

sockaddr_in to_sockaddr(const PeerAddr& a) {
    sockaddr_in s{};
    s.sin_family = AF_INET;
    s.sin_addr.s_addr = htonl(a.ip);
    s.sin_port = htons(a.port);
    return s;
}

}  // namespace

std::string to_string(const PeerAddr& a) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%u.%u.%u.%u:%u", (a.ip >> 24) & 255, (a.ip >> 16) & 255,
                  (a.ip >> 8) & 255, a.ip & 255, a.port);
    return buf;
}

bool parse_ipv4(const std::string& text, std::uint16_t port, PeerAddr* out, std::string* error) {
    in_addr a{};
    if (::inet_pton(AF_INET, text.c_str(), &a) != 1) {
        *error = "'" + text + "' is not an IPv4 address (dotted quad, e.g. 10.0.0.2)";
        return false;
    }
    out->ip = ntohl(a.s_addr);
    out->port = port;
    return true;
}

UdpDatagram::~UdpDatagram() {
    if (fd_ >= 0) ::close(fd_);
}

bool UdpDatagram::open(const PeerAddr& local, const PeerAddr& peer, std::string* error) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd_ < 0) {
        *error = std::string("udp: socket() failed: ") + std::strerror(errno);
        return false;
    }
    // Control traffic first in the host's queues; failure is harmless (needs no privilege for <= 6).
    int prio = 6;
    (void)::setsockopt(fd_, SOL_SOCKET, SO_PRIORITY, &prio, sizeof prio);
    const int on = 1;  // kernel receive timestamps (without them the arrival is the poll's time)
    (void)::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
    int tos = IPTOS_LOWDELAY;
    (void)::setsockopt(fd_, IPPROTO_IP, IP_TOS, &tos, sizeof tos);
    // Room for bursts: 1 MiB is ~6000 packets, 6 s of the peer's traffic. SO_RCVBUFFORCE goes past
    // net.core.rmem_max with CAP_NET_ADMIN; without it the kernel caps SO_RCVBUF (best effort).
    int want = kReceiveBuffer;
    if (::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want) != 0)
        (void)::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &want, sizeof want);
    socklen_t ol = sizeof rcvbuf_;
    (void)::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf_, &ol);
    sockaddr_in s = to_sockaddr(local);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&s), sizeof s) != 0) {
        *error = "udp: cannot bind " + to_string(local) + ": " + std::strerror(errno) +
                 (errno == EADDRINUSE ? " (another teleopd running? check link.bind_port)"
                  : errno == EADDRNOTAVAIL ? " (no interface has that address; check link.bind)"
                                           : "");
        ::close(fd_);
        fd_ = -1;
        return false;
    }
    socklen_t sl = sizeof s;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&s), &sl);
    local_ = PeerAddr{ntohl(s.sin_addr.s_addr), ntohs(s.sin_port)};
    peer_ = peer;
    return true;
}

void UdpDatagram::lock_to_peer(const PeerAddr& peer) noexcept {
    if (fd_ < 0 || locked_ || !(peer == peer_)) return;
    const sockaddr_in s = to_sockaddr(peer);
    // connect() of a UDP socket only records the address (no packet is sent); failure leaves the
    // socket as it was, filtered by the endpoint as before.
    locked_ = ::connect(fd_, reinterpret_cast<const sockaddr*>(&s), sizeof s) == 0;
}

IoStatus UdpDatagram::send(const std::uint8_t* data, std::size_t len) noexcept {
    const sockaddr_in s = to_sockaddr(peer_);
    const ssize_t n = ::sendto(fd_, data, len, MSG_DONTWAIT | MSG_NOSIGNAL,
                               reinterpret_cast<const sockaddr*>(&s), sizeof s);
    if (n == static_cast<ssize_t>(len)) return IoStatus::kOk;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return IoStatus::kEmpty;
    return IoStatus::kError;  // includes ECONNREFUSED from an earlier ICMP: the peer is not up yet
}

IoStatus UdpDatagram::recv(std::uint8_t* buf, std::size_t cap, std::size_t* len,
                           PeerAddr* from) noexcept {
    for (;;) {
        sockaddr_in s{};
        iovec iov{buf, cap};
        alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
        msghdr m{};
        m.msg_name = &s;
        m.msg_namelen = sizeof s;
        m.msg_iov = &iov;
        m.msg_iovlen = 1;
        m.msg_control = control;
        m.msg_controllen = sizeof control;
        const ssize_t n = ::recvmsg(fd_, &m, MSG_DONTWAIT | MSG_TRUNC);
        if (n >= 0) {
            *len = static_cast<std::size_t>(n);
            *from = PeerAddr{ntohl(s.sin_addr.s_addr), ntohs(s.sin_port)};
            arrival_ = 0;
            for (cmsghdr* c = CMSG_FIRSTHDR(&m); c != nullptr; c = CMSG_NXTHDR(&m, c)) {
                if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_TIMESTAMPNS) continue;
                timespec ts{};
                std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
                arrival_ = static_cast<rt::Nanos>(ts.tv_sec) * rt::kSecond + ts.tv_nsec;
            }
            return IoStatus::kOk;
        }
        if (errno == EINTR) continue;
        if (errno == EAGAIN || errno == EWOULDBLOCK) return IoStatus::kEmpty;
        if (errno == ECONNREFUSED) continue;  // ICMP from an earlier send; not a datagram
        return IoStatus::kError;
    }
}

rt::Nanos UdpDatagram::stamp(rt::Nanos) noexcept {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<rt::Nanos>(ts.tv_sec) * rt::kSecond + ts.tv_nsec;
}

}  // namespace teleop::link
