#include "ipc/telemetry_reader.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "ipc/telemetry_layout.hpp"
#include "ipc/telemetry_writer.hpp"

namespace teleop::ipc {

using namespace layout;

const char* writer_state_name(WriterState s) noexcept {
    switch (s) {
        case WriterState::live: return "live";
        case WriterState::closed: return "closed";
        case WriterState::dead: return "stale (writer not running)";
        case WriterState::replaced: return "replaced";
    }
    return "?";
}

namespace {

const char* file_kind(mode_t m) {
    if (S_ISDIR(m)) return "a directory";
    if (S_ISFIFO(m)) return "a FIFO";
    if (S_ISSOCK(m)) return "a socket";
    if (S_ISCHR(m)) return "a character device";
    if (S_ISBLK(m)) return "a block device";
    return "a special file";
}

}  // namespace

std::uint64_t ChannelCursor::written() const noexcept { return load_acquire(written_); }

// The seqlock read (docs/ipc.md). s1 (acquire) must say "sample n complete"; the payload words
// are loaded with acquire, so if any of them comes from a later write, the later write's odd
// seq is visible to the final s2 load and the copy is discarded as overwritten (lost).
ChannelCursor::Poll ChannelCursor::next(void* out) noexcept {
    // Bounded: each pass either returns or consumes one sample number.
    for (std::uint64_t pass = 0; pass <= 2 * capacity_ + 2; ++pass) {
        const std::uint64_t head = load_acquire(written_);
        if (next_ >= head) return Poll::empty;
        if (head - next_ > capacity_) {  // the ring lapped us: those samples are gone
            lost_ += head - capacity_ - next_;
            next_ = head - capacity_;
        }
        const std::byte* slot = slots_ + (next_ & (capacity_ - 1)) * stride_;
        const auto* seq = reinterpret_cast<const std::uint64_t*>(slot);
        const std::uint64_t s1 = load_acquire(seq);
        if (s1 < seq_done(next_)) return Poll::empty;  // only a corrupt writer gets here
        if (s1 == seq_done(next_)) {
            auto* dst = static_cast<std::byte*>(out);
            for (std::uint32_t i = 0; i < words_; ++i) {
                const std::uint64_t w = load_acquire(seq + 1 + i);
                const std::uint32_t at = 8 * i;
                const std::uint32_t n = sample_bytes_ - at < 8 ? sample_bytes_ - at : 8;
                std::memcpy(dst + at, &w, n);
            }
            const std::uint64_t s2 = load_relaxed(seq);
            if (s2 == s1) {
                ++next_;
                ++delivered_;
                return Poll::sample;
            }
        }
        ++lost_;  // overwritten before or while we copied it
        ++next_;
    }
    return Poll::empty;
}

Result<SegmentReader> SegmentReader::open(std::string_view name) {
    using R = Result<SegmentReader>;
    const std::string path = segment_path(name);
    if (!valid_name(name)) {
        return R::fail("telemetry segment name '" + std::string(name) + "' is invalid: 1..31 characters of [A-Za-z0-9_.-]");
    }
    // O_NONBLOCK: a FIFO under a segment's name must not hang the reader (it is refused below).
    const int fd = shm_open(segment_shm_name(name).c_str(), O_RDONLY | O_NONBLOCK, 0);
    if (fd < 0) {
        const int e = errno;
        if (e == ENOENT) {
            return R::fail("telemetry segment " + path + " does not exist: is its writer running? (`teleop-telemetry --list` shows the segments)");
        }
        if (e == EACCES) {
            return R::fail("cannot open telemetry segment " + path + ": permission denied (mode 0640: run as the writer's user or group)");
        }
        return R::fail("cannot open telemetry segment " + path + ": " + std::strerror(e));
    }
    struct stat st {};
    if (fstat(fd, &st) != 0) {
        const int e = errno;
        close(fd);
        return R::fail("cannot stat telemetry segment " + path + ": " + std::strerror(e));
    }
    if (!S_ISREG(st.st_mode)) {
        close(fd);
        return R::fail(path + " is " + file_kind(st.st_mode) + ", not a telemetry segment (a regular file)");
    }
    const auto file_bytes = static_cast<std::uint64_t>(st.st_size);
    if (file_bytes < sizeof(SegmentHeader)) {
        close(fd);
        return R::fail("telemetry segment " + path + " is truncated: the file is " + std::to_string(file_bytes) +
                       " bytes, smaller than the " + std::to_string(sizeof(SegmentHeader)) + "-byte header");
    }
    // Read-only: nothing a reader does can write into the writer's memory.
    void* map = mmap(nullptr, file_bytes, PROT_READ, MAP_SHARED, fd, 0);
    const int map_errno = errno;
    close(fd);
    if (map == MAP_FAILED) return R::fail("cannot map telemetry segment " + path + ": " + std::strerror(map_errno));
    SegmentReader r;
    r.base_ = static_cast<const std::byte*>(map);
    r.bytes_ = file_bytes;
    r.dev_ = st.st_dev;
    r.ino_ = st.st_ino;
    r.info_.path = path;
    const std::string err = decode_segment(r.base_, file_bytes, r.info_, r.ring_offsets_);
    if (!err.empty()) return R::fail("telemetry segment " + path + ": " + err);
    return R::ok(std::move(r));
}

SegmentReader::SegmentReader(SegmentReader&& other) noexcept { *this = std::move(other); }

SegmentReader& SegmentReader::operator=(SegmentReader&& other) noexcept {
    if (this == &other) return *this;
    if (base_ != nullptr) munmap(const_cast<std::byte*>(base_), bytes_);
    info_ = std::move(other.info_);
    ring_offsets_ = std::move(other.ring_offsets_);
    base_ = other.base_;
    bytes_ = other.bytes_;
    dev_ = other.dev_;
    ino_ = other.ino_;
    other.base_ = nullptr;
    other.bytes_ = 0;
    return *this;
}

SegmentReader::~SegmentReader() {
    if (base_ != nullptr) munmap(const_cast<std::byte*>(base_), bytes_);
}

WriterState SegmentReader::writer_state() const {
    const auto* h = reinterpret_cast<const SegmentHeader*>(base_);
    if (load_acquire(&h->state) == static_cast<std::uint32_t>(State::closed)) return WriterState::closed;
    struct stat st {};
    if (stat(info_.path.c_str(), &st) == 0 && (st.st_dev != dev_ || st.st_ino != ino_)) return WriterState::replaced;
    // A pid can be reused after a crash; the state word makes "closed" exact, "live" is best effort.
    const pid_t pid = info_.writer_pid;
    if (pid > 0 && (kill(pid, 0) == 0 || errno == EPERM)) return WriterState::live;
    return WriterState::dead;
}

ChannelCursor SegmentReader::cursor(std::size_t index, ChannelCursor::Start from) const {
    ChannelCursor c;
    const ChannelSpec& spec = info_.channels.at(index);
    c.spec_ = &spec;
    c.written_ = reinterpret_cast<const std::uint64_t*>(base_ + ring_offsets_[index]);
    c.slots_ = base_ + ring_offsets_[index] + sizeof(RingControl);
    c.capacity_ = spec.capacity;
    c.stride_ = slot_stride(spec.sample_bytes);
    c.sample_bytes_ = spec.sample_bytes;
    c.words_ = (spec.sample_bytes + 7) / 8;
    const std::uint64_t head = load_acquire(c.written_);
    c.next_ = from == ChannelCursor::Start::latest ? head : (head > c.capacity_ ? head - c.capacity_ : 0);
    return c;
}

Result<ChannelCursor> SegmentReader::cursor(std::string_view channel, ChannelCursor::Start from) const {
    for (std::size_t i = 0; i < info_.channels.size(); ++i) {
        if (info_.channels[i].name == channel) return Result<ChannelCursor>::ok(cursor(i, from));
    }
    std::string names;
    for (const auto& c : info_.channels) names += (names.empty() ? "" : ", ") + c.name;
    return Result<ChannelCursor>::fail("telemetry segment " + info_.path + " has no channel '" + std::string(channel) +
                                       "' (it has: " + names + ")");
}

std::vector<SegmentListing> list_segments() {
    std::vector<SegmentListing> out;
    DIR* dir = opendir("/dev/shm");
    if (dir == nullptr) return out;
    while (const dirent* e = readdir(dir)) {
        const std::string_view file = e->d_name;
        if (file.substr(0, 7) != "teleop-" || file.size() == 7) continue;
        SegmentListing l;
        l.name = std::string(file.substr(7));
        l.path = "/dev/shm/" + std::string(file);
        struct stat st {};
        if (stat(l.path.c_str(), &st) == 0) l.file_bytes = static_cast<std::uint64_t>(st.st_size);
        auto r = SegmentReader::open(l.name);
        if (r) {
            l.info = r.value().info();
            l.state = r.value().writer_state();
        } else {
            l.error = r.error();
        }
        out.push_back(std::move(l));
    }
    closedir(dir);
    std::sort(out.begin(), out.end(), [](const SegmentListing& a, const SegmentListing& b) { return a.name < b.name; });
    return out;
}

}  // namespace teleop::ipc
