#include "drivers/can/socketcan.hpp"

#include <cerrno>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace teleop::can {
namespace {

constexpr int kFirstHandPuck = 11, kLastHandPuck = 14;

std::string sys_error(const std::string& what) { return what + ": " + std::strerror(errno); }

}  // namespace

std::unique_ptr<SocketCanBus> SocketCanBus::open(const std::string& ifname, std::string* err) {
    const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        if (err)
            *err = errno == EAFNOSUPPORT || errno == EPROTONOSUPPORT
                       ? sys_error("this kernel has no SocketCAN CAN_RAW sockets") +
                             "; load the can and can_raw modules (modprobe can_raw)"
                       : sys_error("socket(PF_CAN, SOCK_RAW, CAN_RAW)");
        return nullptr;
    }
    auto fail = [&](const std::string& m) {
        if (err) *err = m;
        ::close(fd);
        return std::unique_ptr<SocketCanBus>();
    };
    if (ifname.empty() || ifname.size() >= IFNAMSIZ) return fail("CAN interface name '" + ifname + "' is empty or too long");
    const unsigned idx = ::if_nametoindex(ifname.c_str());
    if (idx == 0)
        return fail("no network interface '" + ifname + "'; list them with `ip link` and set one up with "
                    "`ip link set " + ifname + " up type can bitrate 1000000 restart-ms 100`");
    // Kernel filters: the four hand pucks' group replies, data frames with 11-bit ids only.
    can_filter filters[kLastHandPuck - kFirstHandPuck + 1];
    for (int n = kFirstHandPuck; n <= kLastHandPuck; ++n) {
        filters[n - kFirstHandPuck].can_id = 0x400U | (static_cast<unsigned>(n) << 5);
        filters[n - kFirstHandPuck].can_mask = 0x7E0U | CAN_EFF_FLAG | CAN_RTR_FLAG;
    }
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters, sizeof filters) < 0)
        return fail(sys_error("setsockopt(CAN_RAW_FILTER)"));
    const can_err_mask_t errs = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_ACK | CAN_ERR_BUSOFF |
                                CAN_ERR_BUSERROR | CAN_ERR_RESTARTED;
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errs, sizeof errs) < 0)
        return fail(sys_error("setsockopt(CAN_RAW_ERR_FILTER)"));
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(idx);
    if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0)
        return fail(sys_error("bind to CAN interface '" + ifname + "'") + "; is it a CAN interface and up?");
    return std::unique_ptr<SocketCanBus>(new SocketCanBus(fd));
}

std::unique_ptr<SocketCanBus> SocketCanBus::from_fd(int fd, std::string* err) {
    const int flags = ::fcntl(fd, F_GETFL);
    if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) < 0) {
        if (err) *err = sys_error("file descriptor " + std::to_string(fd) + " cannot be made non-blocking");
        return nullptr;
    }
    return std::unique_ptr<SocketCanBus>(new SocketCanBus(fd));
}

SocketCanBus::~SocketCanBus() {
    if (fd_ >= 0) ::close(fd_);
}

rt::Nanos SocketCanBus::now() const noexcept {
    timespec ts{};
    ::clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<rt::Nanos>(ts.tv_sec) * rt::kSecond + ts.tv_nsec;
}

bool SocketCanBus::accepts(const Frame& f) const noexcept {
    if (!hand_filter_) return true;
    if (f.is_extended() || f.is_remote()) return false;
    const std::uint32_t from = (f.id >> 5) & 0x1F;
    return (f.id & 0x400U) != 0 && from >= kFirstHandPuck && from <= kLastHandPuck;
}

TxStatus SocketCanBus::send(const Frame& f) noexcept {
    if (f.dlc > 8) {
        ++counters_.tx_errors;
        return TxStatus::kError;
    }
    if (state_ == BusState::kBusOff) {
        ++counters_.tx_errors;
        return TxStatus::kBusOff;
    }
    can_frame cf{};
    cf.can_id = f.id;
    cf.can_dlc = f.dlc;
    std::memcpy(cf.data, f.data, 8);
    // MSG_NOSIGNAL: a vanished peer must not raise SIGPIPE in the real-time thread.
    ssize_t n = ::send(fd_, &cf, sizeof cf, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0 && errno == ENOTSOCK) n = ::write(fd_, &cf, sizeof cf);
    if (n == static_cast<ssize_t>(sizeof cf)) {
        ++counters_.tx_frames;
        if (state_ == BusState::kRestarted || state_ == BusState::kDown) state_ = BusState::kActive;
        return TxStatus::kOk;
    }
    if (n < 0 && (errno == EAGAIN || errno == ENOBUFS)) {
        ++counters_.tx_queue_full;
        return TxStatus::kQueueFull;
    }
    ++counters_.tx_errors;
    if (n < 0 && (errno == ENETDOWN || errno == ENXIO || errno == ENODEV || errno == EPIPE ||
                  errno == ECONNRESET || errno == ENOTCONN)) {
        state_ = BusState::kDown;
        return TxStatus::kDown;
    }
    return TxStatus::kError;
}

void SocketCanBus::on_error_frame(const Frame& f) noexcept {
    ++counters_.rx_error_frames;
    const std::uint32_t cls = f.id & CAN_ERR_MASK;
    if (cls & CAN_ERR_BUSOFF) {
        if (state_ != BusState::kBusOff) ++counters_.bus_off_events;
        state_ = BusState::kBusOff;
        return;
    }
    if (cls & CAN_ERR_RESTARTED) {
        ++counters_.restarts;
        state_ = BusState::kRestarted;
        return;
    }
    if ((cls & CAN_ERR_CRTL) && f.dlc >= 2) {
        const std::uint8_t c = f.data[1];
        if (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE))
            state_ = BusState::kErrorPassive;
        else if (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING))
            state_ = BusState::kErrorWarning;
        else if (c & CAN_ERR_CRTL_ACTIVE)
            state_ = BusState::kActive;
        if (c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) ++counters_.rx_overflow;
    }
}

RxStatus SocketCanBus::receive(Frame& f, rt::Nanos timeout) noexcept {
    const rt::Nanos deadline = now() + (timeout > 0 ? timeout : 0);
    for (;;) {
        can_frame cf{};
        const ssize_t n = ::read(fd_, &cf, sizeof cf);
        if (n == static_cast<ssize_t>(sizeof cf)) {
            Frame in;
            in.id = cf.can_id;
            in.dlc = cf.can_dlc;
            std::memcpy(in.data, cf.data, 8);
            if (in.is_error()) {
                on_error_frame(in);
                continue;
            }
            if (in.dlc > 8) {
                ++counters_.rx_malformed;
                continue;
            }
            if (!accepts(in)) {
                ++counters_.rx_filtered;
                continue;
            }
            if (state_ == BusState::kDown) state_ = BusState::kActive;
            ++counters_.rx_frames;
            f = in;
            return RxStatus::kFrame;
        }
        if (n > 0) {  // a record that is not a struct can_frame
            ++counters_.rx_malformed;
            continue;
        }
        if (n == 0) {  // the peer of a stream/seqpacket fd is gone
            state_ = BusState::kDown;
            return RxStatus::kDown;
        }
        if (errno == EINTR) continue;
        if (errno == ENETDOWN || errno == ENODEV || errno == ENXIO || errno == ECONNRESET) {
            state_ = BusState::kDown;
            return RxStatus::kDown;
        }
        if (errno != EAGAIN && errno != EWOULDBLOCK) return RxStatus::kError;
        const rt::Nanos left = deadline - now();
        if (left <= 0) return state_ == BusState::kBusOff ? RxStatus::kBusOff : RxStatus::kTimeout;
        pollfd p{fd_, POLLIN, 0};
        const int ms = static_cast<int>((left + rt::kMillisecond - 1) / rt::kMillisecond);
        const int r = ::poll(&p, 1, ms);
        if (r < 0 && errno != EINTR) return RxStatus::kError;
        if (r > 0 && (p.revents & (POLLERR | POLLNVAL)) && !(p.revents & POLLIN)) {
            state_ = BusState::kDown;
            return RxStatus::kDown;
        }
    }
}

}  // namespace teleop::can
