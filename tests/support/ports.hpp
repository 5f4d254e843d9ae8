// UDP ports for tests that run real sockets: ephemeral ones the kernel picks (bind port 0, read it
// back), so two runs on one machine never collide, and whether another process has bound one yet
// (read from /proc/net/udp, which binds nothing itself and so cannot take the port from it).
#pragma once

#include <arpa/inet.h>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <netinet/in.h>
#include <sstream>
#include <string>
#include <sys/socket.h>
#include <unistd.h>
#include <vector>

namespace teleop::test {

// n distinct free UDP ports on 127.0.0.1 (empty on a socket error). All n sockets stay open until
// the last port is read back, so the kernel cannot hand out one port twice; then they are closed
// for the program under test to bind.
inline std::vector<std::uint16_t> free_udp_ports(std::size_t n) {
    std::vector<int> fds;
    std::vector<std::uint16_t> ports;
    for (std::size_t i = 0; i < n; ++i) {
        const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
        if (fd < 0) break;
        fds.push_back(fd);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        socklen_t len = sizeof a;
        if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
            ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0)
            break;
        ports.push_back(ntohs(a.sin_port));
    }
    for (int fd : fds) ::close(fd);
    if (ports.size() != n) ports.clear();
    return ports;
}

// True if a UDP socket of this network namespace (IPv4 or IPv6, any address) is bound to port.
inline bool udp_port_bound(std::uint16_t port) {
    for (const char* table : {"/proc/net/udp", "/proc/net/udp6"}) {
        std::ifstream in(table);
        std::string line;
        std::getline(in, line);  // header
        while (std::getline(in, line)) {
            std::istringstream f(line);
            std::string slot, local;
            f >> slot >> local;  // "12:" "0100007F:B98C"
            const auto colon = local.rfind(':');
            if (colon != std::string::npos && std::strtoul(local.c_str() + colon + 1, nullptr, 16) == port) return true;
        }
    }
    return false;
}

}  // namespace teleop::test
