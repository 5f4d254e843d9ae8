#include "drivers/can/can_log.hpp"

#include <cerrno>
#include <cstring>
#include <limits>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace teleop::can {
namespace {

constexpr char kHex[] = "0123456789ABCDEF";

int hexval(char c) noexcept {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

char* put_dec(char* p, std::uint64_t v, int width) noexcept {
    char tmp[24];
    int n = 0;
    do {
        tmp[n++] = static_cast<char>('0' + v % 10);
        v /= 10;
    } while (v != 0);
    while (n < width) tmp[n++] = '0';
    while (n > 0) *p++ = tmp[--n];
    return p;
}

}  // namespace

std::size_t format_line(const Frame& f, rt::Nanos t, const char* ifname, char* out, std::size_t cap) noexcept {
    char line[96];
    char* p = line;
    if (t < 0) t = 0;
    *p++ = '(';
    p = put_dec(p, static_cast<std::uint64_t>(t / rt::kSecond), 10);
    *p++ = '.';
    p = put_dec(p, static_cast<std::uint64_t>((t % rt::kSecond) / rt::kMicrosecond), 6);
    *p++ = ')';
    *p++ = ' ';
    for (int i = 0; i < 16 && ifname[i]; ++i) *p++ = ifname[i];
    *p++ = ' ';
    if (f.is_extended() || f.is_error()) {
        const std::uint32_t id = f.id & (kEffMask | kErrFlag);
        for (int i = 7; i >= 0; --i) *p++ = kHex[(id >> (4 * i)) & 0xF];
    } else {
        const std::uint32_t id = f.id & kSffMask;
        for (int i = 2; i >= 0; --i) *p++ = kHex[(id >> (4 * i)) & 0xF];
    }
    *p++ = '#';
    const int dlc = f.dlc > 8 ? 8 : f.dlc;
    if (f.is_remote()) {
        *p++ = 'R';
        if (dlc > 0) *p++ = static_cast<char>('0' + dlc);  // as candump writes it; the parser reads it back
    } else {
        for (int i = 0; i < dlc; ++i) {
            *p++ = kHex[f.data[i] >> 4];
            *p++ = kHex[f.data[i] & 0xF];
        }
    }
    *p++ = '\n';
    const auto n = static_cast<std::size_t>(p - line);
    if (n > cap) return 0;
    std::memcpy(out, line, n);
    return n;
}

const char* to_string(ParseStatus s) noexcept {
    switch (s) {
        case ParseStatus::kOk: return "ok";
        case ParseStatus::kBlank: return "blank line";
        case ParseStatus::kBadTimestamp: return "bad timestamp, expected (sec.usec)";
        case ParseStatus::kBadInterface: return "bad interface name";
        case ParseStatus::kBadId: return "bad CAN id, expected 3 or 8 hex digits before '#'";
        case ParseStatus::kBadData: return "bad data, expected up to 8 hex byte pairs";
        case ParseStatus::kCanFd: return "CAN FD frame (##), not supported on this bus";
    }
    return "?";
}

ParseStatus parse_line(const char* s, std::size_t len, LogEntry& out) noexcept {
    std::size_t i = 0;
    auto skip_ws = [&] { while (i < len && (s[i] == ' ' || s[i] == '\t')) ++i; };
    skip_ws();
    if (i == len || s[i] == '\n' || s[i] == '\r') return ParseStatus::kBlank;
    if (s[i++] != '(') return ParseStatus::kBadTimestamp;
    std::uint64_t sec = 0, usec = 0;
    int digits = 0;
    while (i < len && s[i] >= '0' && s[i] <= '9' && digits < 12) sec = sec * 10 + static_cast<std::uint64_t>(s[i++] - '0'), ++digits;
    if (digits == 0 || i == len || s[i++] != '.') return ParseStatus::kBadTimestamp;
    digits = 0;
    while (i < len && s[i] >= '0' && s[i] <= '9' && digits < 6) usec = usec * 10 + static_cast<std::uint64_t>(s[i++] - '0'), ++digits;
    if (digits != 6 || i == len || s[i++] != ')') return ParseStatus::kBadTimestamp;
    // 12 digits of seconds do not fit in int64 ns past 9 223 372 035 s (year 2262; found by
    // tests/fuzz/fuzz_canlog, regression_timestamp_overflow.log).
    if (sec > static_cast<std::uint64_t>((std::numeric_limits<rt::Nanos>::max() - rt::kSecond) / rt::kSecond))
        return ParseStatus::kBadTimestamp;
    out.t = static_cast<rt::Nanos>(sec) * rt::kSecond + static_cast<rt::Nanos>(usec) * rt::kMicrosecond;
    skip_ws();
    std::size_t n = 0;
    while (i < len && s[i] != ' ' && s[i] != '\t' && s[i] != '\n') {
        // A NUL or control byte would cut the stored name short (found by fuzz_canlog).
        if (n == 16 || static_cast<unsigned char>(s[i]) < 0x21 || s[i] == 0x7F) return ParseStatus::kBadInterface;
        out.ifname[n++] = s[i++];
    }
    out.ifname[n] = '\0';
    if (n == 0) return ParseStatus::kBadInterface;
    skip_ws();
    std::uint32_t id = 0;
    int id_digits = 0;
    while (i < len && hexval(s[i]) >= 0 && id_digits < 9) id = (id << 4) | static_cast<std::uint32_t>(hexval(s[i++])), ++id_digits;
    if (i == len || s[i] != '#' || (id_digits != 3 && id_digits != 8)) return ParseStatus::kBadId;
    ++i;
    Frame f;
    if (id_digits == 3) {
        if (id > kSffMask) return ParseStatus::kBadId;
        f.id = id;
    } else {
        f.id = (id & kErrFlag) ? (id & (kErrFlag | kEffMask)) : ((id & kEffMask) | kEffFlag);
    }
    if (i < len && s[i] == '#') return ParseStatus::kCanFd;
    if (i < len && s[i] == 'R') {
        f.id |= kRtrFlag;
        ++i;
        if (i < len && s[i] >= '0' && s[i] <= '8') f.dlc = static_cast<std::uint8_t>(s[i++] - '0');
    } else {
        int b = 0;
        while (i < len && s[i] != '\n' && s[i] != '\r' && s[i] != ' ') {
            if (s[i] == '.') {
                ++i;
                continue;
            }
            if (i + 1 >= len || hexval(s[i]) < 0 || hexval(s[i + 1]) < 0 || b == 8) return ParseStatus::kBadData;
            f.data[b++] = static_cast<std::uint8_t>((hexval(s[i]) << 4) | hexval(s[i + 1]));
            i += 2;
        }
        f.dlc = static_cast<std::uint8_t>(b);
    }
    out.f = f;
    return ParseStatus::kOk;
}

std::unique_ptr<LogWriter> LogWriter::open(const std::string& path, const std::string& ifname,
                                           std::string* err, std::size_t capacity) {
    // O_APPEND, never O_TRUNC: an existing log may be another process's live one (a second
    // instance given the same file), and truncating it under that writer leaves NUL bytes.
    // O_NONBLOCK: a FIFO in its place must not hang start-up (it is refused below).
    // 0640: the log holds every command the hand got; teleop's group (lab users) may read it.
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC | O_NOCTTY | O_NONBLOCK, 0640);
    if (fd < 0) {
        if (err)
            *err = "cannot open CAN log file '" + path + "' for writing: " + std::strerror(errno) +
                   "; check the directory exists and is writable, or leave can_log empty";
        return nullptr;
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        ::close(fd);
        if (err) *err = "CAN log file '" + path + "' is not a regular file; name a file, or leave can_log empty";
        return nullptr;
    }
    return std::make_unique<LogWriter>(fd, ifname, capacity);
}

LogWriter::LogWriter(int fd, const std::string& ifname, std::size_t capacity)
    : fd_(fd), buf_(new char[capacity]), cap_(capacity) {
    std::strncpy(ifname_, ifname.c_str(), 16);
}

LogWriter::~LogWriter() {
    flush();
    if (fd_ >= 0) ::close(fd_);
}

void LogWriter::append(const Frame& f, rt::Nanos t) noexcept {
    char line[96];
    const std::size_t n = format_line(f, t, ifname_, line, sizeof line);
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    if (n == 0 || cap_ - (head - tail) < n) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
        return;
    }
    for (std::size_t k = 0; k < n; ++k) buf_[(head + k) % cap_] = line[k];
    head_.store(head + n, std::memory_order_release);
    lines_.fetch_add(1, std::memory_order_relaxed);
}

bool LogWriter::flush() noexcept {
    std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t head = head_.load(std::memory_order_acquire);
    while (tail != head) {
        const std::size_t off = tail % cap_;
        std::size_t chunk = head - tail;
        if (chunk > cap_ - off) chunk = cap_ - off;
        const ssize_t w = ::write(fd_, buf_.get() + off, chunk);
        if (w < 0) {
            if (errno == EINTR) continue;
            write_errno_ = errno;
            return false;
        }
        tail += static_cast<std::size_t>(w);
        tail_.store(tail, std::memory_order_release);
        written_ += static_cast<std::uint64_t>(w);
    }
    // here the file ends where the buffer did: after a whole line
    if (max_bytes_ > 0 && written_ >= max_bytes_) rotate();
    return true;
}

void LogWriter::rotate_at(std::uint64_t max_bytes, const std::string& path) noexcept {
    max_bytes_ = max_bytes;
    path_ = path;
    struct stat st {};
    written_ = ::fstat(fd_, &st) == 0 ? static_cast<std::uint64_t>(st.st_size) : 0;
}

// Called at a line boundary (the buffer drained), so both files hold whole candump lines.
void LogWriter::rotate() noexcept {
    const std::string old = path_ + ".1";
    if (::rename(path_.c_str(), old.c_str()) != 0) {
        max_bytes_ = 0;  // cannot rotate: keep appending rather than lose frames
        return;
    }
    const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC | O_NOCTTY, 0640);
    if (fd < 0) {
        max_bytes_ = 0;  // the renamed file still takes the frames
        return;
    }
    ::close(fd_);
    fd_ = fd;
    written_ = 0;
    ++rotations_;
}

TxStatus LoggedBus::send(const Frame& f) noexcept {
    const TxStatus s = inner_.send(f);
    if (s == TxStatus::kOk) log_.append(f, inner_.now());
    return s;
}

RxStatus LoggedBus::receive(Frame& f, rt::Nanos timeout) noexcept {
    const RxStatus s = inner_.receive(f, timeout);
    if (s == RxStatus::kFrame) log_.append(f, inner_.now());
    return s;
}

}  // namespace teleop::can
